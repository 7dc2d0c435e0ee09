#pragma once
/// \file commands.h
/// \brief One function per subcommand; each throws stsculpt errors, cli.cpp maps them to exit codes.

#include <ostream>
#include <string>
#include <vector>

namespace stsculpt::cli {

int info_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int detect_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int pick_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int copy_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int clip_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int generate_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int paste_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int render_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int preview_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

} // namespace stsculpt::cli
