include(${CMAKE_CURRENT_SOURCE_DIR}/dataset.cmake)
