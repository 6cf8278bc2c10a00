# `host3r render` end to end: renders a two-mesh OBJ scene and checks every output file, the
# camera file, and the errors for bad options.
set(dir ${WORK_DIR}/cmd_render_test)
file(REMOVE_RECURSE ${dir})
file(MAKE_DIRECTORY ${dir})
file(WRITE ${dir}/cube.obj "v -0.1 -0.1 -0.1\nv 0.1 -0.1 -0.1\nv 0.1 0.1 -0.1\nv -0.1 0.1 -0.1\nv -0.1 -0.1 0.1\nv 0.1 -0.1 0.1\nv 0.1 0.1 0.1\nv -0.1 0.1 0.1\nf 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n")
file(WRITE ${dir}/tet.obj "v 0.15 0 0\nv 0.3 0 0\nv 0.2 0.15 0\nv 0.2 0.05 0.15\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n")

include(${CMAKE_CURRENT_LIST_DIR}/../cmake/host3r_expect_run.cmake)

expect_run(ARGS render --mesh ${dir}/cube.obj --mesh ${dir}/tet.obj --out ${dir}/out --views 2 --size 160x120
           --camera 150,140,80.5,60.2 --points RC 0)
foreach(k 000 001)
  foreach(suffix rgb.png mask.png depth.exr depth.png normals.png points.exr)
    if(NOT EXISTS ${dir}/out/view_${k}_${suffix})
      message(FATAL_ERROR "missing output view_${k}_${suffix}")
    endif()
  endforeach()
endforeach()
file(READ ${dir}/out/cameras.json cameras)
string(JSON n LENGTH "${cameras}")
string(JSON fx GET "${cameras}" 1 fx)
string(JSON width GET "${cameras}" 1 width)
if(NOT n EQUAL 2 OR NOT fx EQUAL 150 OR NOT width EQUAL 160)
  message(FATAL_ERROR "cameras.json: ${n} views, fx ${fx}, width ${width}; expected 2, 150, 160")
endif()
expect_run(ARGS render --mesh ${dir}/cube.obj --out ${dir}/bad --camera 1,2,3 RC 1 STDERR "--camera '1,2,3': 3 values, expected 4")
expect_run(ARGS render --mesh ${dir}/cube.obj --out ${dir}/bad --egl-platform wayland RC 1 STDERR "EGL platform 'wayland'")
expect_run(ARGS render --mesh ${dir}/missing.obj --out ${dir}/bad RC 1 STDERR "missing.obj")
