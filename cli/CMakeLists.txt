add_executable(motif
  main.cpp commands.cpp model_options.cpp forward_runner.cpp
  cmd_inspect.cpp cmd_forward.cpp cmd_convert.cpp cmd_tokenize.cpp cmd_preprocess.cpp cmd_merge.cpp)
target_link_libraries(motif PRIVATE motif_model motif_lora motif_data CLI11::CLI11 motif_warnings)
motif_use_pch(motif)
