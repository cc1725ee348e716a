"""The built wheel installs one top-level name, `wolfnav`, and survives an unrelated wheel that ships
`services/` being installed over it and uninstalled again (issue 17: with top-level services/,
sim2d/ and schemas/ that toy wheel overwrote and then deleted wolfnav's own files). Both go in by
pip, into a fresh venv, where wolfnav then passes the user examples (`pytest examples/`: the
testing kit and its pytest plugin as a user gets them, not this checkout)."""
import os
import shutil
import site as site_module
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

from tests.procs import REPO

pytestmark = pytest.mark.process


def _wheel(src: Path, out: Path) -> Path:
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(out), str(src)],
                   check=True, capture_output=True, timeout=300)
    return next(out.glob("*.whl"))


@pytest.fixture(scope="module")
def wolfnav_wheel(tmp_path_factory) -> Path:
    return _wheel(REPO, tmp_path_factory.mktemp("wheel"))


def test_the_wheel_has_one_top_level_package(wolfnav_wheel):
    with zipfile.ZipFile(wolfnav_wheel) as z:
        tops = {n.split("/")[0] for n in z.namelist()}
        names = z.namelist()
    assert {t for t in tops if not t.endswith(".dist-info")} == {"wolfnav"}
    # the data the packaged commands need travels with it
    assert "wolfnav/sim2d/scenarios/paper-s2.toml" in names
    assert any(n.startswith("wolfnav/schemas/msg/") and n.endswith(".msg") for n in names)


def test_wolfnav_and_its_examples_run_after_a_wheel_with_services_came_and_went(wolfnav_wheel, tmp_path):
    """pip installs the wheel into a fresh venv, then a toy wheel shipping top-level services/ and
    uninstalls that again; the installed wolfnav then passes `pytest examples/` (from a copy of the
    folder): a lockstep run of the default graph with the user's own controller, and replays."""
    toy = tmp_path / "toy"
    (toy / "services").mkdir(parents=True)
    (toy / "services" / "__init__.py").write_text("")
    (toy / "services" / "cli.py").write_text("raise SystemExit('toy')\n")
    (toy / "pyproject.toml").write_text(textwrap.dedent("""
        [build-system]
        requires = ["setuptools>=68"]
        build-backend = "setuptools.build_meta"
        [project]
        name = "toy-services"
        version = "1.0"
        [tool.setuptools]
        packages = ["services"]
    """))
    toy_wheel = _wheel(toy, tmp_path / "toywheel")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    purelib = subprocess.run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                             check=True, capture_output=True, text=True).stdout.strip()
    # wolfnav alone goes into the venv, by pip; its dependencies (and pytest) come from this
    # environment's site-packages, added behind the venv's own (a .pth there adds the path but
    # runs none of that folder's .pth files: this checkout's editable install stays out).
    deps = [p for p in site_module.getsitepackages() if Path(p).is_dir()]
    Path(purelib, "test-deps.pth").write_text("\n".join(deps) + "\n")

    def pip(*args: str) -> None:
        subprocess.run([sys.executable, "-m", "pip", "--python", str(py), *args], check=True, capture_output=True,
                       timeout=300)

    pip("install", "-q", "--no-deps", "--no-index", str(wolfnav_wheel))
    pip("install", "-q", "--no-deps", "--no-index", str(toy_wheel))
    pip("uninstall", "-q", "-y", "toy-services")
    examples = shutil.copytree(REPO / "examples", tmp_path / "examples")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    where = subprocess.run([py, "-c", "import wolfnav.testing; print(wolfnav.testing.__file__)"], env=env, cwd=tmp_path,
                           capture_output=True, text=True, check=True).stdout
    assert where.startswith(purelib), where
    run = subprocess.run([py, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(examples)], env=env, cwd=tmp_path,
                         capture_output=True, text=True, timeout=300, start_new_session=True)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]
    assert "3 passed" in run.stdout, run.stdout[-2000:]
