# ctest helper: runs PROGRAM FILE [RUNS [LANES]] and passes only if it exits 2 with one line on
# stderr matching MESSAGE (a regex) and nothing on stdout.
#   cmake -DPROGRAM=... -DFILE=... [-DRUNS=... [-DLANES=...]] -DMESSAGE=... -P expect_refusal.cmake
execute_process(COMMAND ${PROGRAM} ${FILE} ${RUNS} ${LANES} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "exit ${rc}, expected 2; stderr: ${err}")
endif()
if(NOT out STREQUAL "")
  message(FATAL_ERROR "stdout not empty: ${out}")
endif()
string(REGEX MATCHALL "\n" newlines "${err}")
list(LENGTH newlines lines)
if(NOT lines EQUAL 1 OR NOT err MATCHES "${MESSAGE}")
  message(FATAL_ERROR "expected one line matching '${MESSAGE}', got: ${err}")
endif()
