# An outside project: finds an installed otrack and builds the same program against
# otrack::otrack (header-only) and against otrack::compiled (the static library).
cmake_minimum_required(VERSION 3.20)
project(otrack_consumer LANGUAGES CXX)
find_package(otrack 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE otrack::otrack)
add_executable(consumer_compiled main.cpp)
target_link_libraries(consumer_compiled PRIVATE otrack::compiled)
