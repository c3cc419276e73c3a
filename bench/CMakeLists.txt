# Benchmarks (Google Benchmark). Figures go to docs/BENCHMARKS.md with the command.
function(slgp_add_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE slgp_engine slgp_data benchmark::benchmark)
endfunction()

slgp_add_bench(bench_mlp bench_mlp.cpp)
slgp_add_bench(bench_collect bench_collect.cpp)
