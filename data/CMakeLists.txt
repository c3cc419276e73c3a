# data: the random-policy transition dataset (collection, binary format, statistics).
add_library(slgp_data
  src/dataset.cpp
  src/collect.cpp
  src/dataset_info.cpp
  src/aggregate.cpp
)
target_include_directories(slgp_data PUBLIC include)
target_link_libraries(slgp_data PUBLIC slgp_engine)
