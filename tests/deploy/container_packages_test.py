#!/usr/bin/env python3
"""deploy/container/Containerfile without a container engine (none runs on the CI machine): its
structure is linted, and its runtime stage's package list is checked against the executables
built here (Debian 12, the image's base):

  - every shared library the executables link directly (readelf -d NEEDED) comes from a package
    the runtime stage installs by name;
  - every library ldd resolves (the whole closure) comes from a package that apt installs with
    that list (its Depends/PreDepends closure over the installed packages, apt-cache depends);
  - the files loaded at run time without being linked (Mesa's EGL vendor file and its software
    driver: the stamps' off-screen rendering) come from packages the list names;
  - no -dev package or compiler reaches the runtime stage.

Needs: STSCULPT_BIN_DIR (build/bin); dpkg, apt-cache, readelf, ldd (the machine's own)."""
import glob
import os
import re
import shlex
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.environ["STSCULPT_BIN_DIR"]
EXECUTABLES = ["stsculpt", "stsculpt-server"]
# Loaded with dlopen, so neither readelf nor ldd shows them.
RUN_TIME_FILES = ["/usr/share/glvnd/egl_vendor.d/50_mesa.json", "/usr/lib/*/dri/swrast_dri.so"]
failures = []


def check(ok, message):
    if not ok:
        failures.append(message)


def output(command):
    return subprocess.run(command, capture_output=True, text=True, check=True).stdout


def packages_of(paths):
    """{path: the installed Debian package that owns it (no :arch)} in one dpkg query; a path
    that dpkg does not know under its own name is looked up by its real path. Globs allowed."""
    names = {p: (sorted(glob.glob(p)) or [p])[0] for p in paths}
    query = sorted(set(names.values()) | {os.path.realpath(n) for n in names.values()})
    r = subprocess.run(["dpkg", "-S"] + query, capture_output=True, text=True)
    owner = {}
    for line in r.stdout.splitlines():
        package, sep, path = line.partition(": ")
        if sep and not line.startswith("diversion"):
            owner[path] = package.split(",")[0].split(":")[0].strip()
    return {p: owner.get(n) or owner.get(os.path.realpath(n)) for p, n in names.items()}


def stages(text):
    """[(FROM line, [instructions])]: continuation lines joined, comments dropped."""
    joined = re.sub(r"\\\n", " ", "\n".join(l for l in text.splitlines() if not l.lstrip().startswith("#")))
    result = []
    for line in joined.splitlines():
        line = line.strip()
        if not line:
            continue
        word = line.split()[0].upper()
        if word == "FROM":
            result.append((line, []))
        else:
            check(bool(result), f"instruction before the first FROM: {line}")
            if result:
                result[-1][1].append((word, line[len(word):].strip()))
    return result


def apt_installed(run_argument):
    """The package names of each `apt-get install` in one RUN's shell command."""
    names = []
    for command in re.split(r"&&|;", run_argument):
        words = shlex.split(command)
        if words[:2] == ["apt-get", "install"]:
            names += [w for w in words[2:] if not w.startswith("-")]
    return names


def main():
    with open(ROOT + "/deploy/container/Containerfile") as f:
        parsed = stages(f.read())
    check(len(parsed) == 2, f"expected a build stage and a runtime stage, found {len(parsed)} stages")
    check(re.search(r"\sAS\s+build$", parsed[0][0], re.I) is not None, f"the first stage is not named build: {parsed[0][0]}")
    runtime = parsed[-1][1]
    listed = [name for word, arg in runtime if word == "RUN" for name in apt_installed(arg)]
    check(bool(listed), "the runtime stage installs no packages")
    for name in listed:
        check(not name.endswith("-dev") and name not in ("build-essential", "cmake", "g++", "gcc", "clang"),
              f"build-time package {name} in the runtime stage")

    # The executables' libraries.
    needed, resolved = set(), set()
    for exe in EXECUTABLES:
        path = os.path.join(BIN, exe)
        needed |= set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", output(["readelf", "-d", path])))
        for line in output(["ldd", path]).splitlines():
            m = re.match(r"\s*(\S+) => (/\S+)", line)
            check(m is not None or "=>" not in line, f"ldd {exe}: unresolved: {line.strip()}")
            if m:
                resolved.add(m.group(2))
    library_path = dict(re.findall(r"^\s*(\S+) \([^)]*x86-64[^)]*\) => (\S+)$", output(["ldconfig", "-p"]), re.M))
    owners = packages_of([library_path.get(so, so) for so in needed] + RUN_TIME_FILES + sorted(resolved))
    direct = {}
    for so in sorted(needed):
        check(so in library_path, f"{so} (NEEDED) is not in the linker cache")
        package = owners[library_path.get(so, so)]
        check(package is not None, f"no installed package owns {so}")
        if package:
            direct[so] = package
            check(package in listed, f"{so} comes from {package}, which the runtime stage does not install")
    for f in RUN_TIME_FILES:
        package = owners[f]
        check(package is not None, f"no installed package owns {f}")
        check(package in listed, f"{f} (loaded at run time) comes from {package}, which the runtime stage does not install")

    closure_text = output(["apt-cache", "depends", "--recurse", "--installed", "--no-recommends", "--no-suggests",
                           "--no-conflicts", "--no-breaks", "--no-replaces", "--no-enhances"] + listed)
    closure = {l.split(":")[0] for l in closure_text.splitlines() if l and not l.startswith((" ", "<"))}
    missing = {}
    for lib in sorted(resolved):
        package = owners[lib]
        check(package is not None, f"no installed package owns {lib}")
        if package and package not in closure:
            missing[lib] = package
    check(not missing, "libraries ldd loads that the runtime packages do not bring: " +
          ", ".join(f"{lib} ({p})" for lib, p in missing.items()))

    # The rest of the runtime stage: non-root, volumes for the folders the server is given, health
    # check on the exposed port, both executables copied from the build stage.
    def arguments(word):
        return [arg for w, arg in runtime if w == word]
    users = arguments("USER")
    check(bool(users) and users[-1] not in ("root", "0"), f"the runtime stage runs as {users[-1] if users else 'root'}")
    entry = " ".join(arguments("ENTRYPOINT") + arguments("CMD"))
    volumes = " ".join(arguments("VOLUME"))
    for flag in ("--data-root", "--state-dir"):
        m = re.search(re.escape(flag) + r'",\s*"([^"]+)"', entry)
        check(m is not None, f"the entry point gives no {flag}")
        if m:
            check(f'"{m.group(1)}"' in volumes, f"{flag} {m.group(1)} is not a VOLUME")
    port = re.search(r'"--port",\s*"(\d+)"', entry)
    check(port is not None and port.group(1) in " ".join(arguments("EXPOSE")), "the server's --port is not EXPOSEd")
    health = " ".join(arguments("HEALTHCHECK"))
    check(port is not None and f"127.0.0.1:{port.group(1)}/api/v1/health" in health, f"no health check on /api/v1/health: {health}")
    copies = " ".join(arg for arg in arguments("COPY") if arg.startswith("--from=build"))
    for exe in EXECUTABLES:
        check(f"/build/bin/{exe} " in copies + " ", f"{exe} is not copied from the build stage")

    if failures:
        for f in failures:
            print("FAIL: " + f, file=sys.stderr)
        sys.exit(1)
    print(f"container: {len(listed)} runtime packages cover {len(needed)} linked libraries "
          f"({len(set(direct.values()))} packages), {len(resolved)} loaded by ldd and {len(RUN_TIME_FILES)} run-time files")


if __name__ == "__main__":
    main()
