"""The README's library snippets (the blocks after ``<!-- tested -->``) run as written, in order, in one
namespace: the documented API is the real one."""

from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _blocks() -> list[str]:
    text = README.read_text()
    out = []
    for part in text.split("<!-- tested -->")[1:]:
        body = part.split("```python\n", 1)[1].split("\n```", 1)[0]
        out.append(body)
    return out


def test_readme_snippets_run(tmp_path, monkeypatch):
    blocks = _blocks()
    assert len(blocks) >= 7
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    for i, code in enumerate(blocks):
        exec(compile(code, f"README.md snippet {i + 1}", "exec"), ns)  # noqa: S102 - the documentation's own code
