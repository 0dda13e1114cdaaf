"""MkDocs hook: the repository files the docs link to from outside ``docs/`` (the results'
report and figures, the CHANGELOG) become pages and files of the site, so those links
resolve and are checked like every other.

A page links to them as it does on GitHub, relative to ``docs/`` (``../results/report.md``,
``../CHANGELOG.md``); this hook rewrites those links to the copies it adds under the site's
``repository/`` folder."""

from __future__ import annotations

import pathlib
import re
from typing import Any

from mkdocs.structure.files import File, Files

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHARED = ("results/*.md", "results/*.png", "results/*.json", "results/*.html", "CHANGELOG.md")
LINK = re.compile(r"\]\((\.\./)+((?:results/[^)#\s]+)|CHANGELOG\.md)(#[^)]*)?\)")


def on_files(files: Files, config: Any) -> Files:
    for pattern in SHARED:
        for path in sorted(ROOT.glob(pattern)):
            relative = path.relative_to(ROOT).as_posix()
            files.append(File.generated(config, f"repository/{relative}", abs_src_path=str(path)))
    return files


def on_page_markdown(markdown: str, page: Any, config: Any, files: Files) -> str:
    depth = page.file.src_uri.count("/")
    prefix = "../" * depth

    def rewrite(match: re.Match[str]) -> str:
        return f"]({prefix}repository/{match.group(2)}{match.group(3) or ''})"

    return LINK.sub(rewrite, markdown)
