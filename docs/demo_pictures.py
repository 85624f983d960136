"""Make the README's pictures: the demo's composite and a contact sheet of its passes.

    .venv/bin/python docs/demo_pictures.py        # runs `hairpass demo` into a temporary folder
"""

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

IMG = Path(__file__).resolve().parent / "img"
BIN = Path(sys.executable).parent


def main():
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        subprocess.run([BIN / "hairpass", "demo", "-o", out], check=True)
        shutil.copy(out / "demo_comp.0001.png", IMG / "demo_comp.png")
        subprocess.run([BIN / "hairpass", "review", out, "--sheet", IMG / "demo_passes.png",
                        "-o", Path(tmp) / "review.html"], check=True)
    print(f"wrote {IMG / 'demo_comp.png'} and {IMG / 'demo_passes.png'}")


if __name__ == "__main__":
    main()
