include(${CMAKE_CURRENT_LIST_DIR}/metrics.cmake)
