# Writes HT_OUT from `HT_EXE HT_ARGS...` (the manual page, the bash
# completion: cli/cli_doc.c), failing the build with the program's message
# when it fails.
#   cmake -DHT_EXE=hydrotherm "-DHT_ARGS=--completion;bash" -DHT_OUT=FILE -P ht_doc_gen.cmake
set(ENV{ASAN_OPTIONS} "detect_leaks=0") # a sanitizer build's leak report is not the output
execute_process(COMMAND "${HT_EXE}" ${HT_ARGS} OUTPUT_FILE "${HT_OUT}.tmp" ERROR_VARIABLE err
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  file(REMOVE "${HT_OUT}.tmp")
  message(FATAL_ERROR "hydrotherm ${HT_ARGS} failed (${rc}): ${err}")
endif()
file(RENAME "${HT_OUT}.tmp" "${HT_OUT}")
