# CLI behaviour: --help lists commands, --version, unknown commands/flags are errors with a hint.
include(${CMAKE_CURRENT_LIST_DIR}/../cmake/host3r_expect_run.cmake)

expect_run(ARGS --help RC 0 STDOUT "Commands:.*info")
expect_run(ARGS --version RC 0 STDOUT "^host3r [0-9]+\\.[0-9]+\\.[0-9]+")
expect_run(ARGS infp RC 2 STDERR "unknown command 'infp' \\(did you mean 'info'\\?\\)")
expect_run(ARGS --frobnicate RC 2 STDERR "unknown option '--frobnicate'")
expect_run(ARGS RC 2 STDERR "Usage: host3r")
expect_run(ARGS info --help RC 0 STDOUT "--json")
expect_run(ARGS info --bogus RC 109 STDERR "--bogus")
expect_run(ARGS info --json RC 0 STDOUT "\"version\": ")
expect_run(ARGS inspect --help RC 0 STDOUT "--stats")
expect_run(ARGS inspect /nonexistent/a.npy RC 1 STDERR "/nonexistent/a.npy: file does not exist")
expect_run(ARGS convert --help RC 0 STDOUT "--config")
