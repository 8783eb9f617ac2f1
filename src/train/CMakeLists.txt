# train: pose-aware tuples, hard-negative mining, the tuple loader, logs (CSV,
# TensorBoard, curves PNG), checkpoints and the training loop. Only trainer.cpp and
# triplet_loss.cpp include torch; the rest is torch-free and unit-tested without a model.
add_library(lidarpr_train STATIC
  batch_loader.cpp
  cache_source.cpp
  checkpoint_store.cpp
  curves.cpp
  epoch_plan.cpp
  gradient_buckets.cpp
  gradient_norm.cpp
  info_nce.cpp
  mining.cpp
  pretrainer.cpp
  point_perturbation.cpp
  scalar_table.cpp
  schedule.cpp
  session_pool.cpp
  stop_signal.cpp
  tensor_yaw.cpp
  tensorboard.cpp
  trainer.cpp
  triplet_loss.cpp
  tuples.cpp
  validation.cpp)
target_link_libraries(lidarpr_train
  PUBLIC lidarpr::core lidarpr::data lidarpr::projection lidarpr::model lidarpr::distributed
         Eigen3::Eigen
  PRIVATE OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_include_directories(lidarpr_train SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
lidarpr_set_warnings(lidarpr_train)
add_library(lidarpr::train ALIAS lidarpr_train)
