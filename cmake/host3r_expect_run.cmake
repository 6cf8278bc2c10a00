# expect_run(ARGS arg... RC code [STDOUT regex] [STDERR regex]) for command-line tests run
# with `cmake -DHOST3R=<exe> -P script.cmake`: runs ${HOST3R} with the arguments and fails the
# script when the exit code differs or stdout/stderr do not match the regular expressions.
function(expect_run)
  cmake_parse_arguments(ARG "" "RC;STDOUT;STDERR" "ARGS" ${ARGN})
  execute_process(COMMAND ${HOST3R} ${ARG_ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL ARG_RC)
    message(FATAL_ERROR "host3r ${ARG_ARGS}: exit ${rc}, expected ${ARG_RC}\nstdout: ${out}\nstderr: ${err}")
  endif()
  if(ARG_STDOUT AND NOT out MATCHES "${ARG_STDOUT}")
    message(FATAL_ERROR "host3r ${ARG_ARGS}: stdout does not match '${ARG_STDOUT}':\n${out}")
  endif()
  if(ARG_STDERR AND NOT err MATCHES "${ARG_STDERR}")
    message(FATAL_ERROR "host3r ${ARG_ARGS}: stderr does not match '${ARG_STDERR}':\n${err}")
  endif()
endfunction()
