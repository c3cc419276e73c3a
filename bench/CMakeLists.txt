# Benchmarks (Google Benchmark). Figures go to docs/BENCHMARKS.md with the command.
# The core's measured FMA peak, for the benchmarks that report shares of it.
add_library(slgp_bench_peak STATIC fma_peak.cpp)
target_link_libraries(slgp_bench_peak PUBLIC slgp_engine)

function(slgp_add_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE slgp_engine slgp_data slgp_bench_peak benchmark::benchmark)
endfunction()

slgp_add_bench(bench_kernels bench_kernels.cpp)
# With Debian's libxsmm-dev installed (optional, not in setup.sh), the
# kernels are also measured against libxsmm's JIT GEMM (docs/BENCHMARKS.md).
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(LIBXSMM QUIET libxsmm)
endif()
if(LIBXSMM_FOUND)
  # libxsmm's static library calls BLAS for shapes it does not JIT;
  # libxsmmnoblas, after it (static libraries resolve left to right), stubs them.
  target_include_directories(bench_kernels PRIVATE ${LIBXSMM_INCLUDE_DIRS})
  target_link_libraries(bench_kernels PRIVATE ${LIBXSMM_LINK_LIBRARIES} ${LIBXSMM_LIBDIR}/libxsmmnoblas.a
                        ${LIBXSMM_LINK_LIBRARIES})
  target_compile_definitions(bench_kernels PRIVATE SLGP_BENCH_LIBXSMM)
endif()
slgp_add_bench(bench_mlp bench_mlp.cpp)
slgp_add_bench(bench_collect bench_collect.cpp)
slgp_add_bench(bench_train bench_train.cpp)
slgp_add_bench(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE slgp_render)
slgp_add_bench(bench_planner bench_planner.cpp)
target_link_libraries(bench_planner PRIVATE slgp_render)
slgp_add_bench(bench_gif bench_gif.cpp)
target_link_libraries(bench_gif PRIVATE slgp_render)
slgp_add_bench(bench_language bench_language.cpp)
target_link_libraries(bench_language PRIVATE slgp_render)
