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

Exit status: 0 within budget, 1 over budget, 2 a required build failed.

    python3 bench/firmware_size.py [--offline]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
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
    sections = measure(elf)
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


def run_quietly(command: list[str], cwd: Path, timeout_s: float | None = None) -> str | None:
    """Run a build; None on success, else the tail of its output."""
    try:
        result = subprocess.run(
            command,
            cwd=cwd,
            capture_output=True,
            text=True,
            timeout=timeout_s,
            check=False,
        )
    except subprocess.TimeoutExpired:
        return f"timed out after {timeout_s:.0f} s"
    if result.returncode == 0:
        return None
    return "\n".join((result.stdout + result.stderr).strip().splitlines()[-15:])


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
    args = parser.parse_args(argv)
    project = project_dir()
    within_budget = True

    print("building uno_sim_offline (tools/pio-offline run -e uno_sim_offline) ...", flush=True)
    failure = run_quietly(
        [str(REPO_ROOT / "tools" / "pio-offline"), "run", "-e", "uno_sim_offline"], cwd=project
    )
    if failure is not None:
        print(failure, file=sys.stderr)
        print("firmware_size: the uno_sim_offline build failed", file=sys.stderr)
        return 2
    within_budget &= report(
        "SIMULATION build (env uno_sim_offline): sim adapter instead of AFMotor + Servo, "
        "so without those libraries' flash and RAM",
        project / ".pio" / "offline" / "uno_sim_offline" / "firmware.elf",
    )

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
