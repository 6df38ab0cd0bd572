"""MkDocs hooks of oval's docs site (``mkdocs.yml``): links that leave docs/.

The Markdown in docs/ is read on GitHub too, where a link such as
``../samples/README.md`` opens the repository's file. MkDocs knows only the
pages under docs/, so such a link would be a warning (an error with
``--strict``) even when the file is there. This hook checks each such link
against the repository: a target that does not exist fails the build,
naming the page and the link; one that exists is copied into the site under
``source/`` (Markdown as ``.md.txt``, shown as text) and the link points
there.
"""

from __future__ import annotations

import re
from pathlib import Path

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File

#: an inline Markdown link or image: [text](target "title"), target without a scheme
_LINK = re.compile(r"(!?\[[^\]]*\]\()([^)\s]+)([^)]*\))")
_FENCE = re.compile(r"^(```|~~~)")


def _outside(page_path: str, target: str, docs_dir: Path) -> Path | None:
    """The repository file a relative link from ``page_path`` points to, when
    that is outside docs/; None for links inside docs/ or to the web."""
    if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith(("#", "/")):
        return None
    path = target.split("#", 1)[0]
    if not path:
        return None
    resolved = (docs_dir / Path(page_path).parent / path).resolve()
    if resolved == docs_dir or docs_dir in resolved.parents:
        return None
    return resolved


def _copy_name(target: Path, repo: Path) -> str:
    relative = target.relative_to(repo).as_posix()
    return f"source/{relative}.txt" if target.suffix == ".md" else f"source/{relative}"


def _links(markdown: str):
    """(match) of every link outside fenced code blocks."""
    fenced = False
    for line in markdown.splitlines(keepends=True):
        if _FENCE.match(line.lstrip()):
            fenced = not fenced
            continue
        if not fenced:
            yield from _LINK.finditer(line)


def on_files(files, config):
    docs_dir = Path(config["docs_dir"]).resolve()
    repo = docs_dir.parent
    wanted: dict[str, Path] = {}
    for file in files.documentation_pages():
        text = Path(file.abs_src_path).read_text(encoding="utf-8")
        for match in _links(text):
            target = _outside(file.src_uri, match.group(2), docs_dir)
            if target is None:
                continue
            if not target.is_file() or repo not in target.parents:
                raise PluginError(f"Doc file '{file.src_uri}' contains a link "
                                  f"'{match.group(2)}' to a file that does not exist in the "
                                  f"repository ({target})")  # fmt: skip
            wanted[_copy_name(target, repo)] = target
    for name, target in sorted(wanted.items()):
        files.append(File.generated(config, name, abs_src_path=str(target)))
    return files


def on_page_markdown(markdown, page, config, files):
    docs_dir = Path(config["docs_dir"]).resolve()
    repo = docs_dir.parent
    depth = len(Path(page.file.src_uri).parent.parts)

    def rewrite(match):
        target = _outside(page.file.src_uri, match.group(2), docs_dir)
        if target is None:
            return match.group(0)
        anchor = match.group(2).partition("#")[2]
        link = "../" * depth + _copy_name(target, repo) + (f"#{anchor}" if anchor else "")
        return f"{match.group(1)}{link}{match.group(3)}"

    out, fenced = [], False
    for line in markdown.splitlines(keepends=True):
        if _FENCE.match(line.lstrip()):
            fenced = not fenced
        out.append(line if fenced else _LINK.sub(rewrite, line))
    return "".join(out)
