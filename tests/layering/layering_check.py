#!/usr/bin/env python3
"""Checks that every project #include follows the CMake target graph.

Reads the manifest cmake/layering.cmake writes into the build folder (every target's sources,
FILE_SET HEADERS files and link libraries) and fails, naming file and line, when a source or
header of target T includes a project header owned by a target T does not link, directly or
through the libraries those link (any visibility). Test targets (under tests/) are not checked.

A header belongs to the target whose FILE_SET HEADERS lists it, else to the target listing it as a
source, else to the target(s) compiling the .cc of the same name beside it, else to the one
library compiling sources in its folder; a generated header (gallop/v1/gallop.pb.h) to the
target generating its .cc. An included project header with no
owner is an error too, and so is a header under a --header-sets-cover folder that no FILE_SET
HEADERS lists (those are the folders whose headers are installed).

Known exceptions are listed in ALLOWED below with the reason; an exception whose file is there
but no longer breaks the layering is an error, so the list only shrinks.

Exit status 0 when clean, 1 with one line per problem on stderr, 2 on a usage error.
"""

import argparse
import json
import os
import re
import sys

# (including file, included header) pairs that break the layering on purpose, with the reason.
ALLOWED = {
    ("core/method_options.h", "core/analysis_pipeline.h"):
    "the option table (gallop_options) reaches every option struct through MethodOptions; the "
    "structs live with their stages, which link gallop_options",
    ("core/method_options.h", "core/similarity/motion_model.h"):
    "as above, for MotionModelOptions",
}

INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')
TARGET_NAME = re.compile(r"[A-Za-z0-9_.+-]+")
HEADER_SUFFIXES = (".h", ".hh", ".hpp", ".inc")
SOURCE_SUFFIXES = (".cc", ".cpp", ".cxx", ".c")
LIBRARY_TYPES = ("STATIC_LIBRARY", "SHARED_LIBRARY", "OBJECT_LIBRARY", "MODULE_LIBRARY")


def is_under(path, folder):
    return path == folder or path.startswith(folder.rstrip("/") + "/")


class Graph:
    """The manifest's targets: owners of files and link closures."""

    def __init__(self, manifest, source_dir):
        self.source_dir = os.path.realpath(source_dir)
        # A build folder inside the source tree holds generated files, not project ones.
        binary_dir = manifest.get("binary_dir")
        self.binary_dir = os.path.realpath(binary_dir) if binary_dir else None
        self.targets = manifest["targets"]
        self.owners = {}  # include key ("core/types.h") -> set of target names
        self.files = {}  # target -> project-relative files to scan
        self.header_set_files = set()
        for name, target in self.targets.items():
            base = target["source_dir"]
            files = []
            for entry in target.get("header_set", []):
                rel = self.relative(entry, base)
                if rel:
                    self.header_set_files.add(rel)
                    self.owners.setdefault(rel, set()).add(name)
                    files.append(rel)
            for entry in target.get("sources", []):
                if "$<" in entry:
                    continue
                rel = self.relative(entry, base)
                if rel:
                    files.append(rel)
                    if rel.endswith(HEADER_SUFFIXES):
                        self.owners.setdefault(rel, set()).add(name)
                    continue
                # A generated source in the binary folder: its header, by the path below that
                # folder (the target's public include folder), belongs to this target.
                path = entry if os.path.isabs(entry) else os.path.join(base, entry)
                # Its header may also be a checked-in one in the matching source folder.
                if path.endswith(SOURCE_SUFFIXES) and is_under(path, target["binary_dir"]):
                    key = os.path.relpath(os.path.splitext(path)[0] + ".h", target["binary_dir"])
                    self.owners.setdefault(key, set()).add(name)
                    beside = self.relative(key, base)
                    if beside and os.path.isfile(self.absolute(beside)):
                        self.owners.setdefault(beside, set()).add(name)
            self.files[name] = sorted(set(files))
        # Headers beside a compiled .cc of the same name.
        for name, files in self.files.items():
            for rel in files:
                if rel.endswith(SOURCE_SUFFIXES):
                    header = os.path.splitext(rel)[0] + ".h"
                    if header not in self.owners and os.path.isfile(self.absolute(header)):
                        self.owners.setdefault(header, set())
                    if header in self.owners and header not in self.header_set_files:
                        self.owners[header].add(name)
        # Any other header belongs to the one library compiling sources in its folder.
        libraries_in = {}
        for name, files in self.files.items():
            if self.targets[name]["type"] in LIBRARY_TYPES:
                for rel in files:
                    libraries_in.setdefault(os.path.dirname(rel), set()).add(name)
        for folder, names in libraries_in.items():
            if len(names) != 1:
                continue
            try:
                entries = sorted(os.listdir(self.absolute(folder)))
            except OSError:
                continue
            for entry in entries:
                header = os.path.join(folder, entry)
                if entry.endswith(HEADER_SUFFIXES) and not self.owners.get(header):
                    self.owners[header] = set(names)
        for header, names in self.owners.items():
            for name in names:
                if header not in self.files[name] and os.path.isfile(self.absolute(header)):
                    self.files[name].append(header)
        self.closures = {}

    def absolute(self, rel):
        return os.path.join(self.source_dir, rel)

    def relative(self, entry, base):
        """Project-relative path of a file in the source tree, or None."""
        path = os.path.realpath(entry if os.path.isabs(entry) else os.path.join(base, entry))
        if not is_under(path, self.source_dir):
            return None
        if self.binary_dir and is_under(path, self.binary_dir):
            return None
        return os.path.relpath(path, self.source_dir)

    def links(self, name):
        found = set()
        for entry in self.targets[name].get("link_libraries", []):
            for token in TARGET_NAME.findall(entry):
                if token in self.targets and token != name:
                    found.add(token)
        return found

    def closure(self, name):
        """The target and every target it links, directly or transitively."""
        if name not in self.closures:
            seen = {name}
            todo = [name]
            while todo:
                for dep in self.links(todo.pop()):
                    if dep not in seen:
                        seen.add(dep)
                        todo.append(dep)
            self.closures[name] = seen
        return self.closures[name]


def check(graph, skip_folders, cover_folders):
    problems = []
    used_exceptions = set()
    for name in sorted(graph.files):
        target_dir = graph.relative(graph.targets[name]["source_dir"], graph.source_dir) or ""
        if any(is_under(target_dir, folder) for folder in skip_folders):
            continue
        reach = graph.closure(name)
        for rel in graph.files[name]:
            # A file several targets own is checked once, for the one that links least (ties:
            # the first name).
            owners = sorted(graph.owners.get(rel, ()))
            if len(owners) > 1 and name != min(owners, key=lambda t: len(graph.closure(t))):
                continue
            try:
                with open(graph.absolute(rel), encoding="utf-8", errors="replace") as f:
                    lines = f.readlines()
            except OSError as e:
                problems.append(f"{rel}: {name} lists it but it cannot be read: {e.strerror}")
                continue
            for number, line in enumerate(lines, 1):
                match = INCLUDE.match(line)
                if not match:
                    continue
                header = os.path.normpath(match.group(1))
                header_owners = graph.owners.get(header)
                if header_owners is None:
                    if os.path.isfile(graph.absolute(header)):
                        problems.append(f"{rel}:{number}: includes {header}, which no target owns "
                                        "(list it in a target's FILE_SET HEADERS)")
                    continue  # a system or third-party header
                if header_owners & reach:
                    continue
                if (rel, header) in ALLOWED:
                    used_exceptions.add((rel, header))
                    continue
                problems.append(
                    f"{rel}:{number}: {name} includes {header} of "
                    f"{', '.join(sorted(header_owners))}, which {name} does not link")
    for rel, header in sorted(ALLOWED):
        if (rel, header) not in used_exceptions and os.path.isfile(graph.absolute(rel)):
            problems.append(f"{rel}: the allowed include of {header} no longer breaks the "
                            "layering; remove it from ALLOWED in layering_check.py")
    for folder in cover_folders:
        root = graph.absolute(folder)
        for dirpath, _, filenames in os.walk(root):
            for filename in sorted(filenames):
                rel = os.path.relpath(os.path.join(dirpath, filename), graph.source_dir)
                if filename.endswith(HEADER_SUFFIXES) and rel not in graph.header_set_files:
                    problems.append(f"{rel}: in {folder}/ but in no target's FILE_SET HEADERS, so "
                                    "it is not installed")
    return problems


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("manifest", help="layering.json of a configured build folder")
    parser.add_argument("--source-dir", help="the source tree (default: the manifest's)")
    parser.add_argument("--skip", action="append", default=[],
                        help="folder (relative to the source tree) whose targets are not checked")
    parser.add_argument("--header-sets-cover", action="append", default=[],
                        help="folder every header of which must be in a FILE_SET HEADERS")
    args = parser.parse_args(argv)
    try:
        with open(args.manifest, encoding="utf-8") as f:
            manifest = json.load(f)
    except (OSError, ValueError) as e:
        print(f"layering_check: {args.manifest}: {e}", file=sys.stderr)
        return 2
    graph = Graph(manifest, args.source_dir or manifest["source_dir"])
    problems = check(graph, args.skip, args.header_sets_cover)
    for problem in problems:
        print(problem, file=sys.stderr)
    if problems:
        print(f"layering_check: {len(problems)} problem(s)", file=sys.stderr)
        return 1
    print(f"layering_check: {len(graph.files)} targets, includes follow their links")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
