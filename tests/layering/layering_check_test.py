#!/usr/bin/env python3
"""The layering check on small trees with a manifest of their own: it passes a clean tree and
names file and line of each include that breaks the target graph."""

import json
import os
import subprocess
import sys
import tempfile
import unittest

CHECK = os.path.join(os.path.dirname(os.path.abspath(__file__)), "layering_check.py")


class Tree:
    """A source tree in a temporary folder and the manifest cmake/layering.cmake would write."""

    def __init__(self, root):
        self.root = root
        self.targets = {}

    def write(self, rel, text):
        path = os.path.join(self.root, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)

    def library(self, name, folder, sources, links=(), header_set=()):
        self.targets[name] = {
            "type": "STATIC_LIBRARY",
            "source_dir": os.path.join(self.root, folder),
            "binary_dir": os.path.join(self.root, "build", folder),
            "sources": list(sources),
            "header_set": [os.path.join(self.root, h) for h in header_set],
            "link_libraries": list(links),
        }

    def check(self, *args):
        manifest = os.path.join(self.root, "build", "layering.json")
        os.makedirs(os.path.dirname(manifest), exist_ok=True)
        with open(manifest, "w", encoding="utf-8") as f:
            json.dump({"source_dir": self.root, "binary_dir": os.path.join(self.root, "build"),
                       "targets": self.targets}, f)
        return subprocess.run([sys.executable, CHECK, manifest, *args], capture_output=True,
                              text=True, check=False)


class LayeringCheckTest(unittest.TestCase):

    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.tree = Tree(self.dir.name)
        t = self.tree
        t.write("core/types.h", "#pragma once\n")
        t.write("core/types.cc", '#include "core/types.h"\n')
        t.write("core/analysis/strain.h", '#pragma once\n#include "core/types.h"\n')
        t.write("core/analysis/strain.cc", '#include "core/analysis/strain.h"\n')
        t.write("storage/store.h", '#pragma once\n#include <vector>\n#include "core/types.h"\n')
        t.write("storage/store.cc", '#include "storage/store.h"\n')
        t.library("gallop_types", "core", ["types.cc"], header_set=["core/types.h"])
        t.library("gallop_analysis", "core", ["analysis/strain.cc"], ["gallop_types"],
                  header_set=["core/analysis/strain.h"])
        t.library("gallop_storage", "storage", ["store.cc"], ["gallop_types", "absl::status"])

    def tearDown(self):
        self.dir.cleanup()

    def test_a_tree_whose_includes_follow_the_links_passes(self):
        result = self.tree.check()
        self.assertEqual(result.returncode, 0, result.stderr)

    def test_a_header_including_a_header_of_an_unlinked_target_fails_naming_file_and_line(self):
        self.tree.write("storage/store.h", '#pragma once\n#include "core/types.h"\n'
                        '#include "core/analysis/strain.h"\n')
        result = self.tree.check()
        self.assertEqual(result.returncode, 1)
        self.assertIn("storage/store.h:3: gallop_storage includes core/analysis/strain.h of "
                      "gallop_analysis, which gallop_storage does not link", result.stderr)

    def test_a_link_through_another_library_makes_the_include_legal(self):
        self.tree.write("storage/store.h", '#pragma once\n#include "core/analysis/strain.h"\n')
        self.tree.targets["gallop_pipeline"] = dict(self.tree.targets["gallop_types"],
                                                    sources=[], header_set=[],
                                                    link_libraries=["gallop_analysis"])
        self.tree.targets["gallop_storage"]["link_libraries"] = ["$<LINK_ONLY:gallop_pipeline>"]
        result = self.tree.check()
        self.assertEqual(result.returncode, 0, result.stderr)

    def test_a_lower_target_including_a_higher_one_fails(self):
        self.tree.write("core/types.cc", '#include "core/types.h"\n#include "storage/store.h"\n')
        result = self.tree.check()
        self.assertEqual(result.returncode, 1)
        self.assertIn("core/types.cc:2: gallop_types includes storage/store.h of gallop_storage",
                      result.stderr)

    def test_an_included_project_header_that_no_target_owns_fails(self):
        self.tree.write("common/shared.h", "#pragma once\n")
        self.tree.write("storage/store.cc", '#include "common/shared.h"\n')
        result = self.tree.check()
        self.assertEqual(result.returncode, 1)
        self.assertIn("storage/store.cc:1: includes common/shared.h, which no target owns",
                      result.stderr)

    def test_a_header_outside_every_header_set_of_a_covered_folder_fails(self):
        self.tree.write("core/analysis/unlisted.h", "#pragma once\n")
        result = self.tree.check("--header-sets-cover", "core")
        self.assertEqual(result.returncode, 1)
        self.assertIn("core/analysis/unlisted.h: in core/ but in no target's FILE_SET HEADERS",
                      result.stderr)

    def test_a_generated_source_in_a_build_folder_in_the_tree_owns_its_checked_in_header(self):
        t = self.tree
        t.write("client/viewer/assets.h", "#pragma once\n")
        t.write("build/client/viewer/assets.cc", '#include "client/viewer/assets.h"\n')
        t.write("client/viewer.cc", '#include "client/viewer/assets.h"\n')
        t.library("gallop_assets", "client/viewer",
                  [os.path.join(t.root, "build/client/viewer/assets.cc")])
        t.library("gallop_client", "client", ["viewer.cc"], ["gallop_assets"])
        result = t.check()
        self.assertEqual(result.returncode, 0, result.stderr)
        t.targets["gallop_client"]["link_libraries"] = []
        result = t.check()
        self.assertEqual(result.returncode, 1)
        self.assertIn("client/viewer.cc:1: gallop_client includes client/viewer/assets.h of "
                      "gallop_assets", result.stderr)

    def test_skipped_folders_are_not_checked(self):
        self.tree.write("tests/strain_test.cc", '#include "core/analysis/strain.h"\n')
        self.tree.library("strain_test", "tests", ["strain_test.cc"], ["gallop_types"])
        self.assertEqual(self.tree.check().returncode, 1)
        result = self.tree.check("--skip", "tests")
        self.assertEqual(result.returncode, 0, result.stderr)

    def test_an_unreadable_manifest_is_a_usage_error(self):
        result = subprocess.run([sys.executable, CHECK, os.path.join(self.dir.name, "none.json")],
                                capture_output=True, text=True, check=False)
        self.assertEqual(result.returncode, 2)
        self.assertIn("none.json", result.stderr)


if __name__ == "__main__":
    unittest.main()
