# The test of samples/calibrate_folder.cpp: a small turntable (3 frames 10 degrees apart, a 183-degree division
# lens) rendered by omni_render, calibrated by the sample; calib.json must hold the lens within 2 degrees of the
# rendered view angle, 2 pairs and 3 poses. A missing folder must fail with exit code 1 and say so.
# cmake -DRENDER=omni_render -DSAMPLE=calibrate_folder -DWORK=dir -P test_calibrate_folder.cmake
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
execute_process(COMMAND ${RENDER} --scene room --motion turntable --frames 3 --step 10 --width 384 --height 384
                        --model division --fov 183 --b -1 --spp 2 --seed 0 --quiet --out ${WORK}/render
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "omni_render failed (${rc})")
endif()
execute_process(COMMAND ${SAMPLE} ${WORK}/render/images 183 ${WORK}/calib.json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "calibrate_folder failed (${rc}):\n${out}\n${err}")
endif()
if(NOT out MATCHES "view angle [0-9.]+ deg, 2 pairs, 3 frames")
  message(FATAL_ERROR "unexpected summary: ${out}")
endif()
file(READ ${WORK}/calib.json calib)
string(JSON fov GET ${calib} camera fov_deg)
string(JSON pairs LENGTH ${calib} pairs)
string(JSON poses LENGTH ${calib} poses)
if(NOT pairs EQUAL 2 OR NOT poses EQUAL 3 OR fov LESS 181 OR fov GREATER 185)
  message(FATAL_ERROR "calib.json: fov_deg ${fov}, ${pairs} pairs, ${poses} poses:\n${calib}")
endif()
execute_process(COMMAND ${SAMPLE} ${WORK}/no-such-folder 183 ${WORK}/never.json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 1 OR NOT err MATCHES "does not exist" OR EXISTS ${WORK}/never.json)
  message(FATAL_ERROR "a missing folder: exit ${rc}, stderr: ${err}")
endif()
message(STATUS "calibrate_folder: fov_deg ${fov}, ${pairs} pairs, ${poses} poses")
