#include "cli/cli.h"

#include <exception>
#include <map>

#include "cli/commands.h"
#include "stsculpt/error.h"

namespace stsculpt::cli {

std::string usage()
{
    return "usage: stsculpt COMMAND [ARGS]\n"
           "\n"
           "commands:\n"
           "  info SEQ [--json]              read and validate every frame of a sequence\n"
           "  detect SEQ [--params FILE] [--json]\n"
           "                                 curvature, regions, components, aggregation\n"
           "  pick SEQ --frame T --vertex I [--params FILE] [--json]\n"
           "                                 the space-time feature at a vertex\n"
           "  copy SEQ (--feature ID | --frame T --vertex I) [--params FILE] --out CLIP\n"
           "       [--cut --cut-out DIR] [--representation auto|stamps|relative] [--stamps-only] [--json]\n"
           "                                 write a feature's clip file; --cut also writes the\n"
           "                                 sequence with the feature cut out to DIR. Open frames:\n"
           "                                 auto keeps a stamp where it is within 1% of L(F) in place\n"
           "                                 and on a flat target, else a relative mesh (seated on the\n"
           "                                 target when pasted); --stamps-only = --representation stamps\n"
           "  clip info CLIP [--json]        describe a clip file\n"
           "  clip stamps CLIP --out DIR     write its stamps as EXR and a PNG thumbnail\n"
           "  generate plane|ocean --frames N --out DIR [--size S] [--resolution N] [--format obj|ply|bobj]\n"
           "        [ocean: --wind-speed V --wind-direction DEG --choppiness C --seed S --fps F] [--json]\n"
           "                                 write a procedural target as DIR/frame_%04d.EXT\n"
           "  generate subdivided --source SEQ --levels K --out DIR [--frames N] [--format obj|ply|bobj]\n"
           "        [--json]                 SEQ's frames after K levels of Loop subdivision (test data)\n"
           "  paste --project P.json [--target SEQ] --clip CLIP [--position x,y,z] [--rotation w,x,y,z]\n"
           "        [--scale sx,sy,sz] [--height H] [--start-frame T] [--time-scale S] [--fade-in N]\n"
           "        [--fade-out N] [--in-place] [--params FILE] [--json]\n"
           "                                 add a paste to a project file (--target creates it);\n"
           "                                 --position places the clip's base (a point of the target\n"
           "                                 surface seats it there), rotation and scale turn about it,\n"
           "                                 --height raises closed parts above it; --params records\n"
           "                                 detection parameters in the project\n"
           "  render --project P.json [--frames A-B] [--target SEQ] --format obj|ply|bobj --out DIR [--json]\n"
           "                                 write the edited frames A..B as DIR/frame_%04d.EXT;\n"
           "                                 --target renders the pastes onto another sequence of as\n"
           "                                 many frames (a full-resolution one; cuts do not transfer)\n"
           "  preview --project P.json [--target SEQ] [--frames A-B] [--every N] --out SHEET.png\n"
           "        [--columns C] [--size WxH] [--elevation DEG] [--azimuth DEG] [--zoom Z] [--whole]\n"
           "                                 a contact sheet of the edited frames, looking at the\n"
           "                                 pastes (--whole: at the whole frame), drawn by headless EGL\n"
           "\n"
           "SEQ is a folder of numbered frames (OBJ, PLY, OFF, STL, .bobj.gz) or a printf pattern\n"
           "such as run/frame_%04d.obj. --params takes the JSON body of PUT /animations/{id}/detection.\n"
           "Exit codes: 0 success, 1 failure, 2 usage error.\n";
}

int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err)
{
    using Command = int (*)(const std::vector<std::string>&, std::ostream&, std::ostream&);
    static const std::map<std::string, Command> commands = {
        {"info", info_command},
        {"detect", detect_command},
        {"pick", pick_command},
        {"copy", copy_command},
        {"clip", clip_command},
        {"generate", generate_command},
        {"paste", paste_command},
        {"render", render_command},
        {"preview", preview_command},
    };
    if (args.empty()) {
        err << usage();
        return exit_usage;
    }
    if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
        out << usage();
        return exit_ok;
    }
    auto it = commands.find(args[0]);
    if (it == commands.end()) {
        err << "stsculpt: unknown command '" << args[0] << "'\n\n" << usage();
        return exit_usage;
    }
    try {
        return it->second(std::vector<std::string>(args.begin() + 1, args.end()), out, err);
    } catch (const UsageError& e) {
        err << "stsculpt " << args[0] << ": " << e.what() << "\n";
        return exit_usage;
    } catch (const std::exception& e) {
        err << "stsculpt " << args[0] << ": " << e.what() << "\n";
        return exit_failure;
    }
}

} // namespace stsculpt::cli
