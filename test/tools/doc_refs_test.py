#!/usr/bin/python3
"""Every file the repository cites is in the repository.

Walks the files git tracks (`git ls-files`, plus new files git does not ignore, so that it
passes before they are committed) and fails, listing file:line, for every reference
to a file that does not resolve to a tracked file. Python 3 standard library only. Run:

    python3 test/tools/doc_refs_test.py          (or: ctest -R doc_refs, label "docs")

What counts as a reference
  (a) the target of a markdown link `[text](target)` in a .md file;
  (b) any word ending in `.md` (optionally with `#anchor`), in docs, comments and strings:
      `docs/rig.md`, rs16.md, a path that leaves the repository;
  (c) any path under /work or ../shared, whatever it names (`/work/runs/x`);
  (d) a repository path in backticks whose first part is a tracked top-level folder
      (`common/rig/rig.hpp`, `docs/figures/`, `test/{unit,host}/`, `common/<module>/*.cpp`).

How a reference resolves
  - A path under /work, or through ../shared, or any absolute path: always an error (users
    never see those folders).
  - A markdown link target: relative to the citing file's folder, as a renderer reads it.
  - A path with a slash: relative to the repository root, else to the citing file's folder.
  - A bare name (`rs16.md`, `method.md`): the citing file's folder, then docs/, then
    docs/protocols/, in that order; the first that holds a tracked file of that name wins.
  - A path ending in "/" must be a tracked folder; a path without an extension may name a
    program or test built from a tracked `.cpp` or `.py` of that name. Globs (`*`, `?`,
    `{a,b}`, `<name>` for any one part) must match at least one tracked file.

What is not a reference (kept out so that the test has no false positives)
  - URLs (`scheme://...`, `www.`) and markdown link targets that are URLs, mail or `#anchor`;
  - a `.md` path with a slash whose first part is not a tracked folder, ".", ".." or a
    known outside place (`specs/`, `shared/`): an output the tools write (`out/report.md`);
  - a bare `.md` name quoted as a string in a program ("report.md"): a file the program
    writes, not a citation;
  - backticked words whose first part is not a tracked top-level folder (`build/...`, code).
  - files not scanned: test data (test/data/, test/fuzz/corpus/), binary files, and this
    test (its examples are not citations).
"""
import fnmatch
import os
import re
import subprocess
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))

SKIP_PREFIXES = ("test/data/", "test/fuzz/corpus/")
SELF = "test/tools/doc_refs_test.py"  # its examples are not citations
BARE_DIRS = ("docs", "docs/protocols")
OUTSIDE_FIRST_PARTS = {"specs", "shared"}  # the old locations of notes outside the repo

URL = re.compile(r"\b[a-zA-Z][a-zA-Z0-9+.-]*://\S+|\bwww\.\S+")
MD_LINK = re.compile(r"\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
MD_WORD = re.compile(
    r"(?<![\w.@/~-])((?:\.{1,2}/|/)?(?:[\w.~+-]+/)*[\w~+-][\w.~+-]*\.md)(#[\w-]*)?(?![\w/-])")
BACKTICK = re.compile(r"`([^`\n]+)`")
QUOTED_BARE = re.compile(r"[\"'][\w.-]+\.md[\"']")
OUTSIDE_PATH = re.compile(r"(?<![\w.-])(?:/work/[\w./-]*|(?:\.\./)+shared\b[\w./-]*)")


def git_files():
    """The tracked files, plus new files git does not ignore (not yet committed)."""
    files = set()
    for extra in ([], ["--others", "--exclude-standard"]):
        out = subprocess.run(["git", "ls-files", "-z"] + extra, cwd=REPO, check=True,
                             capture_output=True).stdout.decode("utf-8", "replace")
        files.update(f for f in out.split("\0") if f)
    return sorted(files)


class Index:
    def __init__(self, files):
        self.files = set(files)
        self.dirs = set()
        for f in files:
            parts = f.split("/")
            for i in range(1, len(parts)):
                self.dirs.add("/".join(parts[:i]))
        self.top = {f.split("/")[0] for f in files if "/" in f}
        self.by_name = {}
        for f in files:
            self.by_name.setdefault(os.path.basename(f), set()).add(f)

    def exists(self, path):
        path = os.path.normpath(path)
        if path.startswith(".."):
            return False
        if path in self.files or path in self.dirs:
            return True
        # a program or test built from a source file: `test/tools/rigdecode_test`
        stem = os.path.basename(path)
        return "." not in stem and any(
            f.startswith(path + ".") for f in self.by_name.get(stem + ".cpp", set()) |
            self.by_name.get(stem + ".py", set()))

    def glob(self, pattern):
        pats = expand_braces(re.sub(r"<[^<>/]+>", "*", pattern))
        for p in pats:
            if p.endswith("/"):
                p = p.rstrip("/")
                if any(fnmatch.fnmatchcase(d, p) for d in self.dirs):
                    return True
            elif any(fnmatch.fnmatchcase(f, p) for f in self.files):
                return True
            elif any(fnmatch.fnmatchcase(d, p) for d in self.dirs):
                return True
        return False


def expand_braces(s):
    m = re.search(r"\{([^{}]*)\}", s)
    if not m:
        return [s]
    out = []
    for alt in m.group(1).split(","):
        out.extend(expand_braces(s[:m.start()] + alt + s[m.end():]))
    return out


def is_outside(path):
    return (path.startswith("/") or "../shared" in path or path.startswith("shared/")
            or "/work/" in path or path.startswith("~"))


def resolve(index, citing, path, kind):
    """True when `path`, cited from `citing`, is a tracked file or folder."""
    here = os.path.dirname(citing)
    if kind == "link":
        return index.exists(os.path.join(here, path))
    if "/" in path.rstrip("/"):
        if any(c in path for c in "*?{<"):
            return index.glob(path) or index.glob(os.path.join(here, path))
        return index.exists(path) or index.exists(os.path.join(here, path))
    name = path.rstrip("/")
    for d in (here,) + BARE_DIRS:
        if os.path.normpath(os.path.join(d, name)) in index.files:
            return True
    return index.exists(name)


def references(index, path, text):
    """Yields (line number, reference, kind) for every file reference in a tracked file."""
    is_md = path.endswith(".md")
    for n, line in enumerate(text.split("\n"), 1):
        clean = URL.sub(" ", line)
        seen = set()
        if is_md:
            for m in MD_LINK.finditer(line):
                target = m.group(1).split("#")[0]
                if not target or re.match(r"[a-zA-Z][\w+.-]*:", target):
                    continue
                seen.add(target)
                yield n, target, "link"
        for m in MD_WORD.finditer(clean):
            ref = m.group(1)
            if ref in seen:
                continue
            first = ref.split("/")[0]
            if "/" in ref and not is_outside(ref):
                if first not in index.top and first not in (".", "..") \
                        and first not in OUTSIDE_FIRST_PARTS:
                    continue  # an output path, e.g. out/demo/report/report.md
            if "/" not in ref and not is_md and QUOTED_BARE.search(
                    clean[max(0, m.start() - 1):m.end() + 1]):
                continue  # a file name the program writes
            seen.add(ref)
            yield n, ref, "word"
        for m in OUTSIDE_PATH.finditer(clean):
            if m.group(0) not in seen:
                seen.add(m.group(0))
                yield n, m.group(0), "outside"
        for m in BACKTICK.finditer(clean):
            for word in m.group(1).split():
                word = word.strip(".,;:()[]\"'")
                if word in seen or word.endswith(".md"):
                    continue
                first = word.split("/")[0]
                if "/" not in word or first not in index.top:
                    continue
                if not re.fullmatch(r"[\w./*?{},<>+-]+", word):
                    continue
                seen.add(word)
                yield n, word, "backtick"


def scan(repo=REPO):
    files = git_files()
    index = Index(files)
    problems = []
    for f in files:
        if f.startswith(SKIP_PREFIXES) or f == SELF:
            continue
        full = os.path.join(repo, f)
        try:
            with open(full, "rb") as fh:
                raw = fh.read()
        except OSError:
            continue  # deleted in the working tree, not yet committed
        if b"\0" in raw[:8192]:
            continue
        text = raw.decode("utf-8", "replace")
        for n, ref, kind in references(index, f, text):
            if is_outside(ref):
                problems.append(f"{f}:{n}: {ref}: outside the repository")
            elif not resolve(index, f, ref, kind):
                problems.append(f"{f}:{n}: {ref}: no such file in the repository")
    return problems


class DocRefsTest(unittest.TestCase):
    def test_every_cited_file_is_tracked(self):
        problems = scan()
        self.assertEqual(problems, [], "\n" + "\n".join(problems))


class RulesTest(unittest.TestCase):
    """The rules on a hand-made index, so that a change of the rules shows here."""

    def setUp(self):
        self.index = Index(["docs/rig.md", "docs/protocols/rs16.md", "common/rig/rig.hpp",
                            "common/rs16/msop.cpp", "README.md", "test/unit/a_test.cpp"])

    def refs(self, path, text):
        return [(r, k) for _, r, k in references(self.index, path, text)]

    def test_bare_names_resolve_to_docs(self):
        self.assertTrue(resolve(self.index, "common/rs16/msop.cpp", "rs16.md", "word"))
        self.assertTrue(resolve(self.index, "docs/protocols/rs16.md", "rig.md", "word"))
        self.assertFalse(resolve(self.index, "common/rs16/msop.cpp", "no-such-note.md", "word"))
        self.assertFalse(resolve(self.index, "README.md", "NO_SUCH_NOTE.md", "word"))

    def test_paths_and_links(self):
        self.assertTrue(resolve(self.index, "common/rs16/msop.cpp", "docs/rig.md", "word"))
        self.assertTrue(resolve(self.index, "docs/rig.md", "protocols/rs16.md", "link"))
        self.assertFalse(resolve(self.index, "README.md", "rig.md", "link"))
        self.assertTrue(resolve(self.index, "README.md", "docs/", "link"))
        self.assertTrue(resolve(self.index, "docs/rig.md", "common/{rig,rs16}/", "backtick"))
        self.assertTrue(resolve(self.index, "docs/rig.md", "common/<module>/*.cpp", "backtick"))
        self.assertFalse(resolve(self.index, "docs/rig.md", "common/lcm/*.lcm", "backtick"))

    def test_outside_is_always_an_error(self):
        for ref in ("/work/" + "elsewhere/x.md", "../" + "shared/y.md", "/tmp/x.md"):
            self.assertTrue(is_outside(ref), ref)
        self.assertIn(("/work/runs/tigs", "outside"),
                      self.refs("docs/rig.md", "rigsim --out /work/runs/tigs"))
        self.assertIn(("specs/method.md", "word"),
                      self.refs("common/a.cpp", "// see specs/method.md \"X\""))

    def test_not_references(self):
        self.assertEqual(self.refs("docs/rig.md",
                                   "see https://example.com/a/README.md and `build/x/y.cpp`, "
                                   "writes out/demo/report.md; `a.b` [x](#top) [y](http://z)"),
                         [])
        self.assertEqual(self.refs("tools/demo_report.py", 'path = os.path.join(d, "report.md")'),
                         [])

    def test_what_is_found(self):
        got = self.refs("docs/rig.md", "[r](protocols/rs16.md#x), `common/rig/rig.hpp`, "
                                       "docs/design.md \"One clock\", (no-such-note.md §1.4)")
        self.assertEqual(got, [("protocols/rs16.md", "link"), ("docs/design.md", "word"),
                               ("no-such-note.md", "word"), ("common/rig/rig.hpp", "backtick")])


if __name__ == "__main__":
    unittest.main()
