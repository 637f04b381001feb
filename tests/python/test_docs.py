"""The complete example of docs/PYTHON.md, run as written."""

import os
import re
import subprocess
import sys


def test_python_md_example(source_dir, tmp_path):
    text = open(os.path.join(source_dir, "docs", "PYTHON.md"), encoding="utf-8").read()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "docs/PYTHON.md has no python block"
    script = tmp_path / "example.py"
    script.write_text("\n".join(blocks))
    p = subprocess.run([sys.executable, str(script)], cwd=tmp_path,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "tan-power k =" in p.stdout
    assert (tmp_path / "stimuli" / "manifest.tsv").exists()
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "matplotlib is not installed" in p.stdout
    else:
        assert (tmp_path / "stimulus.png").exists()
