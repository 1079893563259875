# The motif binary: one thin subcommand per file.
# Commands that touch no tensors compile without the torch precompiled header.
set(MOTIF_TORCH_FREE_CLI_SRCS huge_page_heap.cpp cmd_launch.cpp cmd_synth.cpp cmd_build_shards.cpp cmd_shards.cpp cmd_render.cpp)
add_executable(motif
  main.cpp commands.cpp model_options.cpp forward_runner.cpp detector_options.cpp scoring_inputs.cpp
  cmd_inspect.cpp cmd_forward.cpp cmd_convert.cpp cmd_init.cpp cmd_merge.cpp cmd_tokenize.cpp cmd_preprocess.cpp
  cmd_bench.cpp cmd_train.cpp cmd_eval.cpp cmd_score.cpp cmd_rank.cpp cmd_cache_features.cpp cmd_sweep.cpp cmd_serve.cpp
  ${MOTIF_TORCH_FREE_CLI_SRCS})
target_link_libraries(motif PRIVATE motif_serve motif_sweep motif_bench motif_eval motif_train motif_distributed motif_data motif_processor
                      motif_lora motif_weights motif_model motif_kernels motif_common CLI11::CLI11 motif_warnings)
motif_use_pch(motif)
motif_unity(motif)
motif_torch_free(${MOTIF_TORCH_FREE_CLI_SRCS})
# tcmalloc: fresh fp32 matmul outputs are slow under glibc malloc here (first-touch page faults,
# ~20% of a training step measured with perf); --no-as-needed keeps it although no symbol is named.
# A sanitizer build keeps the sanitizer's allocator instead.
if(NOT MOTIF_SANITIZE)
  find_library(TCMALLOC_MINIMAL NAMES tcmalloc_minimal libtcmalloc_minimal.so.4 REQUIRED)
  target_link_libraries(motif PRIVATE -Wl,--no-as-needed ${TCMALLOC_MINIMAL} -Wl,--as-needed)
  # cli/huge_page_heap.cpp wraps tcmalloc's system allocator (gperftools' MallocExtension).
  set_source_files_properties(huge_page_heap.cpp PROPERTIES COMPILE_DEFINITIONS MOTIF_WITH_TCMALLOC)
endif()
install(TARGETS motif RUNTIME DESTINATION bin)
