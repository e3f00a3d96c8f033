#!/usr/bin/env bash
# Headless Chromium and its driver for tests/integration/test_tensorboard_browser.py (Debian
# packages chromium and chromium-driver). Only where apt-get is and we are root; never fails CI:
# where the package registry cannot be reached the browser test skips, and says why.
# Measured on this project's machine: 0.1 s where both are installed; reinstalling chromium,
# chromium-common and chromium-driver without recommends 12.7 s (121 MB); the first install
# here, apt-get update and recommends included (116 new packages), 71 s.
set -uo pipefail
have() { command -v chromium >/dev/null && command -v chromedriver >/dev/null; }
if have; then
    echo "browser: $(chromium --version 2>/dev/null), $(chromedriver --version 2>/dev/null | cut -d' ' -f1-2)"
    exit 0
fi
if ! command -v apt-get >/dev/null || [ "$(id -u)" != 0 ]; then
    echo "browser: not installed (no apt-get, or not root): the browser test will skip" >&2
    exit 0
fi
start=$SECONDS log=$(mktemp)
apt="apt-get -qq -o Acquire::Retries=1 -o Acquire::http::Timeout=20 -o Dpkg::Use-Pty=0"
# No recommends: the test needs the browser and its driver, not a desktop's printing and mDNS.
if timeout 300 bash -c "$apt update && DEBIAN_FRONTEND=noninteractive $apt install -y --no-install-recommends \
        chromium chromium-driver" >"$log" 2>&1 && have; then
    echo "browser: installed in $((SECONDS - start)) s: $(chromium --version 2>/dev/null)"
else
    echo "browser: apt-get could not install chromium (registry unreachable?): the browser test will skip" >&2
    tail -5 "$log" >&2
fi
exit 0
