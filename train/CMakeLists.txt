# The training loop: run config, session, batches, the step, schedule, trainer, feature cache.
motif_library(motif_train
  SRCS train_config.cpp schedule.cpp batch.cpp group_batch.cpp session.cpp step.cpp optimizer.cpp feature_cache.cpp
       data_parallel.cpp trainer.cpp
  DEPS motif_distributed motif_data motif_processor motif_lora motif_weights motif_model motif_common
       nlohmann_json::nlohmann_json yaml-cpp)
motif_torch_free(train_config.cpp schedule.cpp)
