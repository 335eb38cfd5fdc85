"""The view page as one self-contained HTML file (docs/VIEWER.md, "Design"): classic inline
scripts (three.js r111 and its OrbitControls from Debian's libjs-three, then web/viewer.js) and the
data as inline JSON. It opens from file:// with no server and no browser flags; the live server
serves the same page with meta.live set.
"""
from __future__ import annotations

import json
import os
import re
from typing import Dict

kThreeDir = os.environ.get("LVI_THREE_DIR", "/usr/share/javascript/three")
kThreeCopyright = "/usr/share/doc/libjs-three/copyright"
_WEB = os.path.join(os.path.dirname(os.path.abspath(__file__)), "web")


def _read(path: str, what: str) -> str:
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except OSError:
        raise FileNotFoundError(f"{what} {path}: cannot read (install Debian's libjs-three: "
                                f"tools/install-deps.sh)") from None


def _three_licence() -> str:
    """The Expat (MIT) text and three.js's copyright line from Debian's copyright file."""
    text = _read(kThreeCopyright, "three.js copyright file")
    m = re.search(r"^Copyright: (.*three\.js authors.*)$", text, re.M)
    lic = text[text.rfind("License: Expat"):] if "License: Expat" in text else ""
    body = "\n".join(line[1:] if line.startswith(" ") else line for line in lic.splitlines()[1:])
    body = body.replace("\n.\n", "\n\n").replace("--", "- -")
    return f"three.js, {m.group(1) if m else 'three.js authors'}\n{body.strip()}"


def _three_version() -> str:
    js = _read(os.path.join(kThreeDir, "build", "three.min.js"), "three.js")
    m = re.search(r'REVISION\s*=\s*"(\d+)"', js) or re.search(r'REVISION="(\d+)"', js)
    return f"r{m.group(1)}" if m else "unknown revision"


def _safe_script(text: str) -> str:
    """Text that cannot end its <script> element early."""
    return text.replace("</", "<\\/")


def Html(data: Dict) -> str:
    """The page for `data` (scene.Scene.Json, plus frames for a saved run)."""
    template = _read(os.path.join(_WEB, "page.html"), "page template")
    three = _read(os.path.join(kThreeDir, "build", "three.min.js"), "three.js")
    orbit = _read(os.path.join(kThreeDir, "examples", "js", "controls", "OrbitControls.js"), "OrbitControls")
    viewer = _read(os.path.join(_WEB, "viewer.js"), "viewer script")
    parts = {
        "@@THREE_VERSION@@": _three_version(),
        "@@THREE_LICENSE@@": _three_licence(),
        "@@DATA@@": _safe_script(json.dumps(data, separators=(",", ":"), allow_nan=False)),
        "@@THREE@@": _safe_script(three),
        "@@ORBIT@@": _safe_script(orbit),
        "@@VIEWER@@": _safe_script(viewer),
    }
    return re.sub("|".join(re.escape(k) for k in parts), lambda m: parts[m.group(0)], template)


def WriteHtml(data: Dict, out: str) -> int:
    """Writes the page to out; returns its size in bytes. OSError (one line) when it cannot."""
    html = Html(data)
    d = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(d):
        raise FileNotFoundError(f"--html {out}: no such directory {d}")
    with open(out, "w", encoding="utf-8") as f:
        f.write(html)
    return len(html.encode("utf-8"))
