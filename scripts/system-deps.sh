#!/usr/bin/env bash
# Installs the Debian packages the tests need when they are missing (root on CI).
set -euo pipefail
pkgs=()
need() { dpkg -s "$1" >/dev/null 2>&1 || pkgs+=("$1"); }
need mesa-vulkan-drivers
need libvulkan1
need glslang-tools
need chromium
need libegl1
need libgl1
if [ ${#pkgs[@]} -gt 0 ]; then
    if [ "$(id -u)" -ne 0 ]; then
        echo "system-deps: missing ${pkgs[*]}; run as root or install them" >&2
        exit 1
    fi
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${pkgs[@]}" >/dev/null
fi
