add_executable(motif
  main.cpp commands.cpp cmd_inspect.cpp)
target_link_libraries(motif PRIVATE motif_model CLI11::CLI11 motif_warnings)
motif_use_pch(motif)
