# An outside project: finds an installed otrack and builds against otrack::otrack.
cmake_minimum_required(VERSION 3.20)
project(otrack_consumer LANGUAGES CXX)
find_package(otrack 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE otrack::otrack)
