"""Start-up: a command imports only what it runs.

``clampband params`` and every command's ``--help`` run no solver, so none of
them may import numba (about 0.5 s) or scipy; checked in a fresh interpreter.
"""

import subprocess
import sys

HEAVY = ("numba", "scipy")


def _imported_after(argv):
    code = ("import sys\n"
            "from clampband.cli import main\n"
            "try:\n"
            f"    rc = main({argv!r})\n"
            "except SystemExit as exc:\n"
            "    rc = exc.code\n"
            "assert rc in (0, None), rc\n"
            f"print('HEAVY=' + ','.join(m for m in {HEAVY!r} if m in sys.modules))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return _heavy(r.stdout)


def _heavy(stdout):
    line = [x for x in stdout.splitlines() if x.startswith("HEAVY=")][-1]
    return [m for m in line[len("HEAVY="):].split(",") if m]


def test_params_imports_neither_numba_nor_scipy():
    assert _imported_after(["params"]) == []


def test_no_command_help_imports_numba_or_scipy():
    from clampband.cli import cli

    names = sorted(cli.commands)
    assert "branch" in names and "params" in names
    code = ("import sys\n"
            "from clampband.cli import main\n"
            f"for name in {names!r}:\n"
            "    try:\n"
            "        main([name, '--help'])\n"
            "    except SystemExit:\n"
            "        pass\n"
            f"print('HEAVY=' + ','.join(m for m in {HEAVY!r} if m in sys.modules))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert _heavy(r.stdout) == []
