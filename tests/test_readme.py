"""The README's first two commands are the ones CI and users run."""

from conftest import ROOT


def commands():
    text = (ROOT / "README.md").read_text()
    block = text.split("```sh\n", 1)[1].split("```", 1)[0]
    return [line for line in block.splitlines() if line.strip()]


def test_first_command_installs_builds_and_runs_the_pulse_test():
    first = commands()[0]
    assert "pip install -e ." in first and "python build_fmus.py" in first
    assert first.endswith("orchestrate run scenarios/pulse_test.yaml")


def test_ci_runs_the_readme_test_command():
    second = commands()[1]
    assert "pytest" in second
    assert second in (ROOT / ".ci" / "run").read_text()
