"""The README is the front page of the docs in ``docs/``: every link it gives must lead somewhere.

`uv run mkdocs build --strict` (in .ci/run) checks the links, anchors and docstring references of
the docs site itself; the README is not part of that site, so its links are checked here.
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

ROOT = Path(__file__).parent.parent
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def test_every_relative_link_of_the_readme_names_a_file_of_the_repository():
    targets = [t for t in LINK.findall((ROOT / "README.md").read_text(encoding="utf-8")) if "://" not in t]
    assert any(t.startswith("docs/") and t.endswith(".md") for t in targets)  # it links the pages
    missing = [t for t in targets if not (ROOT / t.split("#")[0]).is_file()]
    assert not missing, f"README links to files that do not exist: {missing}"


def test_the_readme_links_every_page_of_the_site_nav_but_the_landing_page_and_the_reference():
    nav = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))["nav"]
    pages = {next(iter(entry.values())) for entry in nav}
    pages -= {"index.md", "reference/", "commands.md"}  # commands.md: the README has its table
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    unlinked = [p for p in sorted(pages) if f"](docs/{p})" not in readme]
    assert not unlinked, f"pages of the docs site the README does not link: {unlinked}"
