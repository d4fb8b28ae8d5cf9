"""The README stands alone: every file it links is in the repository, nothing outside it."""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_readme_links_only_files_of_the_repository():
    text = (ROOT / "README.md").read_text()
    assert "../shared" not in text and "SPEC.md" not in text
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text)
    local = [link for link in links if not re.match(r"[a-z]+://", link)]
    assert "docs/scenarios.md" in local
    for link in local:
        target = (ROOT / link).resolve()
        assert target.is_relative_to(ROOT) and target.exists(), link
    # Paths quoted as code that look like repository files exist too.
    for path in re.findall(r"`((?:docs|fmus|orchestrator|scenarios|benchmarks|tests)/[\w./-]+)`", text):
        assert (ROOT / path).exists(), path
