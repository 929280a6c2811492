"""benchmarks/arm_cover.py: a cover saved by --save and swapped back in gives the package's own
verdicts; the same cover with its radii halved is caught by the judge (false free); a file that is
not a cover is refused."""
import json
import runpy
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet")

ROOT = Path(__file__).resolve().parents[2] / "benchmarks"


@pytest.mark.slow
def test_a_saved_cover_judges_as_the_package_and_a_shrunk_one_is_caught(tmp_path):
    main = runpy.run_path(str(ROOT / "arm_cover.py"))["main"]
    main(["--out", str(tmp_path), "--save", str(tmp_path / "cover.npz")])
    d = dict(np.load(tmp_path / "cover.npz"))
    d["radius"] = d["radius"] * 0.5
    np.savez(tmp_path / "shrunk.npz", **d)
    rows = {}
    for name in ("cover", "shrunk"):
        main(["--out", str(tmp_path / name), "--configs", "60", "--scales", "1", "--paths", "2",
              "--rounds", "1", "--baseline", str(tmp_path / f"{name}.npz")])
        rows[name] = json.loads((tmp_path / name / "arm_cover.json").read_text())
    saved, fitted = rows["cover"]
    keys = ("scene_we_free", "scene_false_free", "noclutter_we_free", "link_false_free", "first_touch")
    assert {k: saved[k] for k in keys} == {k: fitted[k] for k in keys}
    assert fitted["scene_false_free"] == fitted["noclutter_false_free"] == fitted["link_false_free"] == 0
    assert fitted["scene_we_free"] > 0 and fitted["dense_ratio"] > 0
    shrunk = rows["shrunk"][0]
    assert shrunk["link_false_free"] > 0 and shrunk["scene_we_free"] > fitted["scene_we_free"]


def test_a_file_without_the_cover_fields_is_refused(tmp_path):
    np.savez(tmp_path / "bad.npz", radius=np.ones(3))
    main = runpy.run_path(str(ROOT / "arm_cover.py"))["main"]
    with pytest.raises(SystemExit, match="lacks the cover fields"):
        main(["--out", str(tmp_path), "--configs", "0", "--baseline", str(tmp_path / "bad.npz")])
