// `bdpm query FILE KEY...`: one value of a JSON summary on stdout, for scripts (no sed on JSON).
#include <cstdio>
#include <stdexcept>

#include "ref/cli/arguments.h"
#include "ref/cli/commands.h"
#include "ref/core/error.h"
#include "ref/io/json.h"

namespace bdpm::cli {

int queryCommand(const std::vector<std::string>& argv) {
    Arguments args("query",
                   "bdpm query FILE.json KEY [KEY...]   (prints the value at the keys, or array indices, "
                   "given: a string as its text, anything else as one-line JSON)",
                   {});
    if (!args.parseOrPrintHelp(argv)) return 0;
    if (args.positional().size() < 2)
        throw InputError("command line: bdpm query needs a JSON file and at least one key");
    const std::string& path = args.positional()[0];
    const Json document = readJsonFile(path);
    const std::vector<std::string> keys(args.positional().begin() + 1, args.positional().end());
    try {
        std::printf("%s\n", jsonText(jsonAtPath(document, keys)).c_str());
    } catch (const std::runtime_error& error) {
        throw InputError(path, 0, error.what());
    }
    return 0;
}

}  // namespace bdpm::cli
