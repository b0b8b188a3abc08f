"""Progress lines: a rich bar on a terminal, plain ``done i/N`` lines in a log."""

import io

from rich.console import Console

from racebench.harness.progress import Steps, iteration_line


def log_console():
    return Console(file=io.StringIO(), force_terminal=False, width=200)


def test_in_a_log_every_nth_step_and_the_last_are_lines():
    console = log_console()
    with Steps(console, 5, "work", every=2) as steps:
        for i in range(5):
            steps.now(f"step {i}")
            steps.done(seconds=1.5)
    assert console.file.getvalue().splitlines() == ["done 2/5: step 1 (1.5 s)", "done 4/5: step 3 (1.5 s)",
                                                    "done 5/5: step 4 (1.5 s)"]


def test_on_a_terminal_the_bar_is_live_and_prints_no_done_lines():
    console = Console(file=io.StringIO(), force_terminal=True, width=120)
    with Steps(console, 2, "work") as steps:
        assert steps.live
        steps.done("a")
        steps.done("b")
    assert "done 1/2" not in console.file.getvalue() and "2/2" in console.file.getvalue()


def test_solver_lines_go_into_the_open_log_every_n_iterations():
    console = log_console()
    with Steps(console, 1, "run") as steps:
        with iteration_line("mintime hairpin", every=10) as report:
            for i in range(25):
                report(i, f"iteration {i}")
        steps.done("run")
    assert console.file.getvalue().splitlines() == ["mintime hairpin: iteration 0", "mintime hairpin: iteration 10",
                                                    "mintime hairpin: iteration 20", "done 1/1: run (0.0 s)"]
