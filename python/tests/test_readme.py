"""The README's Python snippets run as written, from the repository root, so they cannot go stale."""

import os
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def readme_python_blocks():
    return re.findall(r"```python\n(.*?)```", (REPO / "README.md").read_text(), re.S)


def test_readme_python_snippets_run(tmp_path, capsys):
    blocks = readme_python_blocks()
    assert len(blocks) >= 2, "README.md shows the main job and the rest of the API in python blocks"
    assert "LayoutModel()" in blocks[0] and ".predict(" in blocks[0], "the first block is the main job"
    # A stand-in for the repository root: the README's relative paths read assets/, its outputs land in tmp_path.
    (tmp_path / "assets").symlink_to(REPO / "assets")
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        for k, block in enumerate(blocks):
            exec(compile(block, f"README.md python block {k + 1}", "exec"), {"__name__": "__readme__"})
    finally:
        os.chdir(cwd)
    out = capsys.readouterr().out
    assert out.strip(), "the snippets print their results"
    # The main job wrote the files it says it writes, and its printed score is the sample's, in the level frame.
    for name in ("layout.json", "layout_level.json", "layout.glb"):
        assert (tmp_path / "out" / name).stat().st_size > 0, name
    iou = float(re.search(r"3D IoU (\d+\.\d)", out).group(1))
    assert iou >= 90.0, out
