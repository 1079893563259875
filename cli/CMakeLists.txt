add_executable(motif
  main.cpp commands.cpp cmd_inspect.cpp cmd_tokenize.cpp cmd_preprocess.cpp)
target_link_libraries(motif PRIVATE motif_model motif_data CLI11::CLI11 motif_warnings)
motif_use_pch(motif)
