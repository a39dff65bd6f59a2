"""The real-time factors of ``runner-drake live`` on this machine:

    python benchmarks/live_rtf.py [--browser] [--sim-time 20] [--push-at 8] [--json PATH]

Runs ``runner-drake live --sim-time S --set push.enabled=true --set
push.start=T`` (the scenario's 220 N push to the right, applied by the live
loop as a clicked push would be) and prints what the command prints. With
``--browser`` a headless Chromium (Selenium, SwiftShader WebGL: the
rendering runs on the same CPU cores) shows the page for the whole run.
``--json`` writes the factors parsed from the command's report.
"""

import argparse
import json
import os
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service
    options = Options()
    options.binary_location = "/usr/bin/chromium"
    for arg in ("--headless=new", "--no-sandbox", "--use-gl=swiftshader",
                "--enable-unsafe-swiftshader", "--window-size=800,600"):
        options.add_argument(arg)
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--browser", action="store_true", help="show the page in headless Chromium")
    p.add_argument("--sim-time", type=float, default=20.0)
    p.add_argument("--push-at", type=float, default=8.0)
    p.add_argument("--json", metavar="PATH")
    args = p.parse_args(argv)
    command = [sys.executable, "-m", "runner_drake.cli", "live", "--sim-time",
               str(args.sim_time), "--set", "push.enabled=true", "--set",
               f"push.start={args.push_at}"]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    # The browser starts first, as a user's would be running already.
    driver = _browser() if args.browser else None
    proc = subprocess.Popen(command, cwd=REPO, env=env, stdout=subprocess.PIPE, text=True,
                            bufsize=1)
    lines = []
    for line in proc.stdout:
        line = line.rstrip("\n")
        print(line, flush=True)
        lines.append(line)
        match = re.match(r"live: open (\S+)", line)
        if match and driver is not None:
            driver.get(match.group(1))
    code = proc.wait()
    if driver is not None:
        driver.quit()
    text = "\n".join(lines)
    paced = re.search(r"real-time factor (\S+) \(trotting.*?\), (\S+) \(through", text)
    work = re.search(r"ran at (\S+)x \(trotting\), (\S+)x \(through", text)
    lag = re.search(r"wall clock: (\S+) s \(trotting\), (\S+) s \(through", text)
    result = {"command": " ".join(command[1:]), "browser": args.browser,
              "trot_rtf": float(paced.group(1)), "push_rtf": float(paced.group(2)),
              "trot_headroom": float(work.group(1)), "push_headroom": float(work.group(2)),
              "trot_max_lag_s": float(lag.group(1)), "push_max_lag_s": float(lag.group(2)),
              "kept_real_time": "could not keep real time" not in text}
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    return code


if __name__ == "__main__":
    sys.exit(main())
