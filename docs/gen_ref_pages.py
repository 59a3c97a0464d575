"""Generate one API reference page per module of ``src/heavylift`` at build time.

Run by the mkdocs-gen-files plugin (``mkdocs.yml``). It walks the package tree, so the reference
follows the layout whatever the subpackages are: each module ``heavylift/a/b.py`` becomes the page
``reference/heavylift/a/b.md`` holding ``::: heavylift.a.b`` (a package's ``__init__.py`` its
``index.md``), and ``reference/SUMMARY.md`` is the section's navigation for mkdocs-literate-nav.
No page names a module path by hand.
"""

from __future__ import annotations

from pathlib import Path

import mkdocs_gen_files

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "src"
PACKAGE = SRC / "heavylift"

nav = mkdocs_gen_files.Nav()

for path in sorted(PACKAGE.rglob("*.py")):
    module_path = path.relative_to(SRC).with_suffix("")
    parts = tuple(module_path.parts)
    if any(part.startswith("_") and part != "__init__" for part in parts):
        continue  # private modules (and __main__) are not part of the API
    if parts[-1] == "__init__":
        parts = parts[:-1]
        doc_path = Path(*parts, "index.md")
    else:
        doc_path = Path(*parts).with_suffix(".md")
    nav[parts] = doc_path.as_posix()
    with mkdocs_gen_files.open(Path("reference", doc_path), "w") as page:
        page.write(f"::: {'.'.join(parts)}\n")
    mkdocs_gen_files.set_edit_path(Path("reference", doc_path), path.relative_to(ROOT))

with mkdocs_gen_files.open("reference/SUMMARY.md", "w") as summary:
    summary.writelines(nav.build_literate_nav())
