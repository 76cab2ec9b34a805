#!/usr/bin/env python3
"""Flash and static RAM of the Uno firmware against floorbot's budget.

Builds the `uno_sim_offline` env (tools/pio-offline) and reads its ELF with avr-size:

    flash      = .text + .data            of 32256 bytes (32 KiB minus the 512-byte bootloader)
    static RAM = .data + .bss + .noinit   of  2048 bytes (the stack and nothing else gets the rest)

Budget: at most 50 % of each, so the logic can grow and the stack has room. Where the
PlatformIO registry is unreachable, only the simulation build can be made: it has the sim
adapter (RAM-backed outputs) instead of AFMotor + Servo, so it does not count the code and
RAM of those two libraries. Unless --offline is given, the script also tries
`pio run -e uno` (needs the registry) and measures the real firmware when that works.

With --baseline REV the simulation build of that git revision (e.g. `main`) is measured
too, from a scratch copy (`git archive`), and the change of each figure is printed: the
before/after of a firmware change in one run.

Exit status: 0 within budget, 1 over budget, 2 a required build failed.

    python3 bench/firmware_size.py [--offline] [--baseline REV]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
FLASH_BYTES = 32256  # ATmega328P flash available to the sketch on an Uno [bytes]
RAM_BYTES = 2048  # ATmega328P SRAM [bytes]
BUDGET_PERCENT = 50.0  # floorbot's limit for both [% of the above]
ONLINE_TIMEOUT_S = 900.0  # first online build downloads toolchain and libraries [s]


@dataclass(frozen=True)
class Sections:
    """Sizes of the ELF's allocated sections [bytes]."""

    text: int
    data: int
    bss: int
    noinit: int

    @property
    def flash(self) -> int:
        return self.text + self.data

    @property
    def ram(self) -> int:
        return self.data + self.bss + self.noinit


def project_dir() -> Path:
    """The project measured: FLOORBOT_PROJECT_DIR (as tools/pio-offline), else this repo."""
    return Path(os.environ.get("FLOORBOT_PROJECT_DIR", REPO_ROOT)).resolve()


def parse_avr_size(output: str) -> Sections:
    """Parse `avr-size -A -d` output (lines: section name, size, address)."""
    sizes: dict[str, int] = {}
    for line in output.splitlines():
        fields = line.split()
        if len(fields) == 3 and fields[0].startswith(".") and fields[1].isdigit():
            sizes[fields[0]] = int(fields[1])
    return Sections(
        text=sizes.get(".text", 0),
        data=sizes.get(".data", 0),
        bss=sizes.get(".bss", 0),
        noinit=sizes.get(".noinit", 0),
    )


def measure(elf: Path) -> Sections:
    result = subprocess.run(
        ["avr-size", "-A", "-d", str(elf)], check=True, capture_output=True, text=True
    )
    return parse_avr_size(result.stdout)


def budget_line(label: str, used: int, total: int) -> tuple[str, bool]:
    """One report line and whether it is within budget."""
    percent = 100.0 * used / total
    within = percent <= BUDGET_PERCENT
    verdict = "PASS" if within else "OVER"
    line = (
        f"  {label:<11} {used:6d} B  {percent:5.1f} % of {total:5d} B"
        f"  (budget <= {BUDGET_PERCENT:.0f} %)  {verdict}"
    )
    return line, within


def report(title: str, elf: Path) -> bool:
    """Print the flash and RAM lines of one ELF; True when both are within budget."""
    return report_sections(title, elf, measure(elf))


def report_sections(title: str, elf: Path, sections: Sections) -> bool:
    """Print the flash and RAM lines of measured sections; True when within budget."""
    print(title)
    print(f"  {elf}")
    print(
        f"  .text {sections.text} B, .data {sections.data} B, "
        f".bss {sections.bss} B, .noinit {sections.noinit} B"
    )
    flash_line, flash_ok = budget_line("flash", sections.flash, FLASH_BYTES)
    ram_line, ram_ok = budget_line("static RAM", sections.ram, RAM_BYTES)
    print(flash_line)
    print(ram_line)
    return flash_ok and ram_ok


def run_quietly(
    command: list[str],
    cwd: Path,
    timeout_s: float | None = None,
    env: dict[str, str] | None = None,
) -> str | None:
    """Run a build (with ``env`` added to the environment); None on success, else the tail
    of its output."""
    try:
        result = subprocess.run(
            command,
            cwd=cwd,
            capture_output=True,
            text=True,
            timeout=timeout_s,
            check=False,
            env={**os.environ, **(env or {})},
        )
    except subprocess.TimeoutExpired:
        return f"timed out after {timeout_s:.0f} s"
    if result.returncode == 0:
        return None
    return "\n".join((result.stdout + result.stderr).strip().splitlines()[-15:])


def sim_elf(project: Path) -> Path:
    """The uno_sim_offline ELF of ``project``, once built."""
    return project / ".pio" / "offline" / "uno_sim_offline" / "firmware.elf"


def build_sim(project: Path) -> str | None:
    """Build uno_sim_offline in ``project``; None on success, else the tail of its output."""
    return run_quietly(
        [str(REPO_ROOT / "tools" / "pio-offline"), "run", "-e", "uno_sim_offline"],
        cwd=project,
        env={"FLOORBOT_PROJECT_DIR": str(project)},
    )


def baseline_sections(revision: str) -> Sections | str:
    """The simulation build's sections at git ``revision``, or why they could not be had."""
    with tempfile.TemporaryDirectory(prefix="floorbot-size-") as scratch:
        archive = subprocess.run(
            ["git", "-C", str(REPO_ROOT), "archive", "--format=tar", revision],
            capture_output=True,
            check=False,
        )
        if archive.returncode != 0:
            return f"git archive {revision} failed: {archive.stderr.decode().strip()}"
        subprocess.run(["tar", "-x", "-C", scratch], input=archive.stdout, check=True)
        failure = build_sim(Path(scratch))
        if failure is not None:
            return f"the uno_sim_offline build of {revision} failed:\n{failure}"
        return measure(sim_elf(Path(scratch)))


def print_change(revision: str, before: Sections, after: Sections) -> None:
    print(f"CHANGE against {revision} (simulation build):")
    for label, old, new in (
        ("flash", before.flash, after.flash),
        ("static RAM", before.ram, after.ram),
    ):
        print(f"  {label:<11} {old:6d} B -> {new:6d} B  ({new - old:+d} B)")


def online_pio() -> str | None:
    venv_pio = REPO_ROOT / ".venv" / "bin" / "pio"
    return str(venv_pio) if venv_pio.is_file() else shutil.which("pio")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--offline",
        action="store_true",
        help="do not try `pio run -e uno` (the real firmware; needs the PlatformIO registry)",
    )
    parser.add_argument(
        "--baseline",
        metavar="REV",
        help="also measure the simulation build of this git revision and print the change",
    )
    args = parser.parse_args(argv)
    project = project_dir()
    within_budget = True

    print("building uno_sim_offline (tools/pio-offline run -e uno_sim_offline) ...", flush=True)
    failure = build_sim(project)
    if failure is not None:
        print(failure, file=sys.stderr)
        print("firmware_size: the uno_sim_offline build failed", file=sys.stderr)
        return 2
    sections = measure(sim_elf(project))
    within_budget &= report_sections(
        "SIMULATION build (env uno_sim_offline): sim adapter instead of AFMotor + Servo, "
        "so without those libraries' flash and RAM",
        sim_elf(project),
        sections,
    )
    if args.baseline:
        print(f"building uno_sim_offline of {args.baseline} (git archive) ...", flush=True)
        before = baseline_sections(args.baseline)
        if isinstance(before, str):
            print(before, file=sys.stderr)
            return 2
        print_change(args.baseline, before, sections)

    real_measured = False
    pio = online_pio()
    if args.offline:
        reason = "skipped (--offline)"
    elif pio is None:
        reason = "skipped: no pio (run tools/bootstrap-python)"
    else:
        print("building uno (pio run -e uno; needs the PlatformIO registry) ...", flush=True)
        failure = run_quietly(
            [pio, "run", "-d", str(project), "-e", "uno"], cwd=project, timeout_s=ONLINE_TIMEOUT_S
        )
        if failure is None:
            within_budget &= report(
                "ROBOT build (env uno: AFMotor + Servo)",
                project / ".pio" / "build" / "uno" / "firmware.elf",
            )
            real_measured = True
            reason = ""
        else:
            last_line = failure.splitlines()[-1] if failure else "failed"
            reason = f"not measured: `pio run -e uno` failed ({last_line.strip()})"
    if not real_measured:
        print(f"ROBOT build (env uno: AFMotor + Servo): {reason}")
        print("  -> the figures above are for the SIMULATION build only")

    return 0 if within_budget else 1


if __name__ == "__main__":
    sys.exit(main())
