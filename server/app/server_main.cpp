// Placeholder until the server issue lands: the REST server is specified in
// ../proto (openapi.yaml, to come) and ../../shared/spec/rest-api.md.
#include <cstdio>
#include <cstring>

int main(int argc, char** argv)
{
    const bool help = argc == 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0);
    std::fputs("usage: stsculpt-server --host 127.0.0.1 --port 8080 --data-root DIR --state-dir DIR [--demo]\n"
               "The REST server is not built yet; use the batch CLI `stsculpt` meanwhile.\n",
               help ? stdout : stderr);
    return help ? 0 : 2;
}
