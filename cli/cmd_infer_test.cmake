# `host3r infer` flags reach the pipeline: a 5-frame synthetic sequence through the GT-depth
# mode with the defaults and with --direction best --relative-pose pnp; infer.json records
# the options and edges.json how each direction's pose was found. Bad values are errors.
set(dir ${WORK_DIR}/cmd_infer_test)
file(REMOVE_RECURSE ${dir})
file(MAKE_DIRECTORY ${dir})
include(${CMAKE_CURRENT_LIST_DIR}/../cmake/host3r_expect_run.cmake)

expect_run(ARGS datagen sequence --config ${SOURCE_DIR}/configs/demo/sequence.yaml --set seed=7
           --set sequence.frames=5 --out ${dir}/seq RC 0)

# check_run(OUT DIRECTION POSE): infer.json options and every ok direction's pose_from.
function(check_run out direction pose)
  file(READ ${out}/infer.json info)
  string(JSON got_direction GET "${info}" options direction)
  string(JSON got_pose GET "${info}" options relative_pose)
  if(NOT got_direction STREQUAL direction OR NOT got_pose STREQUAL pose)
    message(FATAL_ERROR "${out}/infer.json: direction '${got_direction}', relative_pose '${got_pose}'; "
                        "expected '${direction}', '${pose}'")
  endif()
  file(READ ${out}/edges.json edges)
  string(JSON n LENGTH "${edges}" edges)
  if(NOT n EQUAL 10)
    message(FATAL_ERROR "${out}/edges.json: ${n} edges, expected 10 (5 frames, all pairs)")
  endif()
  math(EXPR last "${n} - 1")
  foreach(k RANGE ${last})
    foreach(side forward backward)
      string(JSON from GET "${edges}" edges ${k} ${side} pose_from)
      if(NOT from STREQUAL pose)
        message(FATAL_ERROR "${out}/edges.json: edge ${k} ${side} pose_from '${from}', expected '${pose}'")
      endif()
    endforeach()
    string(JSON used GET "${edges}" edges ${k} direction_used)
    if(direction STREQUAL "mean" AND NOT used STREQUAL "mean")
      message(FATAL_ERROR "${out}/edges.json: edge ${k} direction_used '${used}', expected 'mean'")
    endif()
    if(direction STREQUAL "best" AND used STREQUAL "mean")
      message(FATAL_ERROR "${out}/edges.json: edge ${k} direction_used 'mean' with --direction best")
    endif()
  endforeach()
endfunction()

set(common --frames ${dir}/seq/rgb --masks ${dir}/seq/mask --pointmaps-from-depth ${dir}/seq --num-frames 5)
expect_run(ARGS infer ${common} --out ${dir}/default RC 0)
check_run(${dir}/default mean procrustes)
expect_run(ARGS infer ${common} --direction best --relative-pose pnp --out ${dir}/best_pnp RC 0)
check_run(${dir}/best_pnp best pnp)
expect_run(ARGS infer ${common} --relative-pose homography --out ${dir}/bad RC 2
           STDERR "--relative-pose: homography not in \\{pnp,procrustes,matches\\}")
expect_run(ARGS infer ${common} --direction worst --out ${dir}/bad RC 2
           STDERR "--direction: worst not in \\{mean,best\\}")
# Ground-truth pointmaps have no descriptors and no per-frame features: the matches route and
# the similarity pair selection say so.
expect_run(ARGS infer ${common} --relative-pose matches --out ${dir}/bad RC 1
           STDERR "needs a model with a matching head")
expect_run(ARGS infer ${common} --pairs similar:2 --out ${dir}/bad RC 1
           STDERR "needs per-frame features")
# --photometric: auto is off with ground-truth pointmaps (infer.json), on works there, and it
# cannot refine PnP's poses or take a value outside auto|on|off.
file(READ ${dir}/default/infer.json info)
string(JSON photometric GET "${info}" options photometric)
if(photometric)
  message(FATAL_ERROR "${dir}/default/infer.json: photometric is ${photometric} with --pointmaps-from-depth (auto = off)")
endif()
expect_run(ARGS infer ${common} --photometric on --out ${dir}/photometric RC 0)
file(READ ${dir}/photometric/infer.json info)
string(JSON photometric GET "${info}" options photometric)
if(NOT photometric)
  message(FATAL_ERROR "${dir}/photometric/infer.json: photometric is ${photometric} with --photometric on")
endif()
expect_run(ARGS infer ${common} --photometric on --relative-pose pnp --out ${dir}/bad RC 1
           STDERR "--photometric refines the procrustes or matches poses")
expect_run(ARGS infer ${common} --photometric maybe --out ${dir}/bad RC 2
           STDERR "--photometric: maybe not in \\{auto,on,off\\}")
