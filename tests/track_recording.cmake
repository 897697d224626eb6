# A recording tracked as a user would: otrack-make-scene writes a scene, otrack-track tracks
# it, otrack-evaluate holds the trajectory to the ground truth.
# -DMAKE_SCENE=... -DTRACK=... -DEVALUATE=... -DWORK_DIR=... -DSCENE_ARGS="a;b" -DTRACK_ARGS="a;b" -DBOUNDS="a;b"
# -DTRACK_SAYS=<regex otrack-track's output must match>
file(REMOVE_RECURSE ${WORK_DIR})
function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}${err}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc})")
  endif()
  set(last_output "${out}${err}" PARENT_SCOPE)
endfunction()
run(otrack-make-scene ${MAKE_SCENE} ${SCENE_ARGS} --out ${WORK_DIR})
run(otrack-track ${TRACK} --camera ${WORK_DIR}/camera.yaml --tool ${WORK_DIR}/tool.yaml
    --input ${WORK_DIR}/frames/frame_%05d.png --tum ${WORK_DIR}/estimate.tum ${TRACK_ARGS})
if(DEFINED TRACK_SAYS AND NOT last_output MATCHES "${TRACK_SAYS}")
  message(FATAL_ERROR "otrack-track did not say '${TRACK_SAYS}'")
endif()
run(otrack-evaluate ${EVALUATE} -e ${WORK_DIR}/estimate.tum -t ${WORK_DIR}/groundtruth.tum ${BOUNDS})
