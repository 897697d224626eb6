# Runs a program that must fail, and checks that it says why.
# -DCOMMAND="prog;arg;..." -DEXPECT=<regex>
execute_process(COMMAND ${COMMAND} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "'${COMMAND}' succeeded, but it must fail:\n${out}${err}")
endif()
if(NOT "${out}${err}" MATCHES "${EXPECT}")
  message(FATAL_ERROR "'${COMMAND}' failed (${rc}) without saying '${EXPECT}':\n${out}${err}")
endif()
