#!/usr/bin/env bash
# Installs the Debian packages listed in tools/debian-packages.txt.
# Used by the README's two commands and by .ci/run, so the list lives in one place.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
pkgs=$(grep -v '^\s*#' "$here/debian-packages.txt" | tr -s ' \n' ' ')
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
# shellcheck disable=SC2086
$SUDO apt-get install -y -q --no-install-recommends $pkgs
