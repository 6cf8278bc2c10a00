#pragma once
// Declarations of every subcommand's entry point. Each lives beside its library (cmd_*.cpp).
namespace host3r::cli {
int cmd_info(int argc, char** argv);
int cmd_inspect(int argc, char** argv);
int cmd_eval(int argc, char** argv);
int cmd_datagen(int argc, char** argv);
int cmd_render(int argc, char** argv);
int cmd_convert(int argc, char** argv);
int cmd_train(int argc, char** argv);
int cmd_recon(int argc, char** argv);
int cmd_infer(int argc, char** argv);
}  // namespace host3r::cli
