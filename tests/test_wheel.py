"""The built wheel installs one top-level name, `wolfnav`, and survives an unrelated wheel that ships
`services/` being installed over it and uninstalled again (issue 17: with top-level services/,
sim2d/ and schemas/ that toy wheel overwrote and then deleted wolfnav's own files). Installed by
pip into a fresh venv, it passes the user examples (`pytest examples/`: the testing kit and its
pytest plugin as a user gets them, not this checkout)."""
import json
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


def _install(wheel: Path, target: Path) -> list[str]:
    """Unpack a wheel as pip does into `target`; the files it added (its RECORD)."""
    with zipfile.ZipFile(wheel) as z:
        z.extractall(target)
        record = next(n for n in z.namelist() if n.endswith(".dist-info/RECORD"))
        return [line.split(",")[0] for line in z.read(record).decode().splitlines() if line]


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


def test_wolfnav_runs_after_a_wheel_with_services_came_and_went(wolfnav_wheel, tmp_path):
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
    site = tmp_path / "site"
    _install(wolfnav_wheel, site)
    toy_files = _install(toy_wheel, site)
    for name in toy_files:  # what `pip uninstall toy-services` removes
        (site / name).unlink(missing_ok=True)
    # The installed copy, not this checkout: the target dir comes first on the path, and the run's
    # services inherit PYTHONPATH; dependencies come from the test's own environment.
    env = dict(os.environ, PYTHONPATH=str(site))
    where = subprocess.run([sys.executable, "-c", "import wolfnav; print(wolfnav.__file__)"], env=env,
                           cwd=tmp_path, capture_output=True, text=True, check=True).stdout
    assert where.startswith(str(site))
    run = subprocess.run([sys.executable, "-m", "wolfnav", "run", "paper-s1", "--rate", "0", "--no-record",
                          "--json"], env=env, cwd=tmp_path, capture_output=True, text=True, timeout=240,
                         start_new_session=True)
    assert run.returncode == 0, run.stderr[-2000:]
    summary = json.loads(run.stdout.strip().splitlines()[-1])
    assert summary["reached"] is True


def test_the_examples_pass_with_the_wheel_pip_installed_in_a_fresh_venv(wolfnav_wheel, tmp_path):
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
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-deps", "--no-index",
                    str(wolfnav_wheel)], check=True, capture_output=True, timeout=300)
    examples = shutil.copytree(REPO / "examples", tmp_path / "examples")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    where = subprocess.run([py, "-c", "import wolfnav.testing; print(wolfnav.testing.__file__)"], env=env, cwd=tmp_path,
                           capture_output=True, text=True, check=True).stdout
    assert where.startswith(purelib), where
    run = subprocess.run([py, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(examples)], env=env, cwd=tmp_path,
                         capture_output=True, text=True, timeout=300, start_new_session=True)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]
    assert "3 passed" in run.stdout, run.stdout[-2000:]
