from __future__ import annotations

import pytest


@pytest.fixture
def run_cli(capsys):
    """Run ``parcc ARGS`` in-process: (exit code, stdout, stderr)."""
    from parcc.cli import main

    def run(*args: str):
        capsys.readouterr()
        code = main(list(args))
        out, err = capsys.readouterr()
        return code, out, err

    return run
