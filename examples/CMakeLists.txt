# Small complete programs, one idea each; they double as otrack's CLI tools.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

function(otrack_add_example name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE otrack::otrack otrack_warnings CLI11::CLI11 nlohmann_json::nlohmann_json ${ARGN})
endfunction()

otrack_add_example(otrack-evaluate otrack_evaluate.cpp)
otrack_add_example(otrack-track otrack_track.cpp)
