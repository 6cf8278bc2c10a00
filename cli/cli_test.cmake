# CLI behaviour: --help lists commands, --version, unknown commands/flags are errors with a hint.
include(${CMAKE_CURRENT_LIST_DIR}/../cmake/host3r_expect_run.cmake)

expect_run(ARGS --help RC 0 STDOUT "Commands:.*info")
expect_run(ARGS --version RC 0 STDOUT "^host3r [0-9]+\\.[0-9]+\\.[0-9]+")
expect_run(ARGS infp RC 2 STDERR "unknown command 'infp' \\(did you mean 'info'\\?\\)")
expect_run(ARGS --frobnicate RC 2 STDERR "unknown option '--frobnicate'")
expect_run(ARGS RC 2 STDERR "Usage: host3r")
expect_run(ARGS info --help RC 0 STDOUT "--json")
expect_run(ARGS info --bogus RC 2 STDERR "--bogus")
# A path option naming a folder where a file is expected is bad input (1), not a usage error.
expect_run(ARGS train --config ${CMAKE_CURRENT_LIST_DIR} --data ${CMAKE_CURRENT_LIST_DIR} RC 1
           STDERR "--config: File is actually a directory: .*cli")
expect_run(ARGS train --config /nonexistent/t.yaml RC 1 STDERR "/nonexistent/t.yaml")
expect_run(ARGS info --json RC 0 STDOUT "\"version\": ")
expect_run(ARGS inspect --help RC 0 STDOUT "--stats")
expect_run(ARGS inspect /nonexistent/a.npy RC 1 STDERR "/nonexistent/a.npy: file does not exist")
expect_run(ARGS convert --help RC 0 STDOUT "--config")
# A deeper decoder from the shipped model (the same function: nn/model test GrowDecoder).
expect_run(ARGS convert --grow-decoder 8 ${SOURCE_DIR}/assets/models/host3r-tiny.safetensors
           ${WORK_DIR}/grown_dec8.safetensors RC 0 STDOUT "decoder 4 -> 8 blocks per view")
expect_run(ARGS convert --grow-decoder 2 ${SOURCE_DIR}/assets/models/host3r-tiny.safetensors
           ${WORK_DIR}/grown_dec2.safetensors RC 1 STDERR "cannot be shallower")
expect_run(ARGS recon --help RC 0 STDOUT "--method")
expect_run(ARGS recon --input /nonexistent/seq --out /nonexistent/out RC 1 STDERR "/nonexistent/seq: reconstruction input folder does not exist")
