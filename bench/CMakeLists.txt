# Benchmarks (Google Benchmark). Figures go to docs/BENCHMARKS.md with the command.
function(slgp_add_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE slgp_engine slgp_data benchmark::benchmark)
endfunction()

slgp_add_bench(bench_mlp bench_mlp.cpp)
slgp_add_bench(bench_collect bench_collect.cpp)
slgp_add_bench(bench_train bench_train.cpp)
slgp_add_bench(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE slgp_render)
slgp_add_bench(bench_planner bench_planner.cpp)
slgp_add_bench(bench_gif bench_gif.cpp)
target_link_libraries(bench_gif PRIVATE slgp_render)
