#!/usr/bin/env bash
# Makes sure Mesa's lavapipe Vulkan driver is installed, recent enough for the GPU tests, and
# prints its version. On Debian 12 (Mesa 22.3.6) it is taken from the backports suite (Mesa 25),
# through the mirror that the machine's own apt sources already name; elsewhere (Debian 13,
# Ubuntu 24.04 and later) the distribution's own package is recent enough.
set -euo pipefail

sudo=""
[ "$(id -u)" -ne 0 ] && sudo=sudo
export DEBIAN_FRONTEND=noninteractive

installed_version() {
  dpkg-query -W -f '${Version}' mesa-vulkan-drivers 2>/dev/null || true
}

# The Mesa major version of a Debian version string such as 25.0.7-2~bpo12+1.
major() {
  local v="${1#*:}"
  echo "${v%%.*}"
}

codename="$(. /etc/os-release 2>/dev/null && echo "${VERSION_CODENAME:-}")"

# Prints "URI|SIGNED-BY" for the first apt source of suite $1 (deb822 or one-line format).
mirror_of() {
  local suite="$1"
  local f
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -e "$f" ] || continue
    awk -v suite="$suite" '
      function flush() {
        if (types ~ /(^| )deb( |$)/ && (" " suites " ") ~ (" " suite " ") && uris != "") {
          split(uris, u, " "); print u[1] "|" signed; found = 1; exit
        }
        types = ""; suites = ""; uris = ""; signed = ""
      }
      /^[ \t]*$/ { flush(); next }
      /^#/ { next }
      tolower($1) == "types:" { $1 = ""; types = substr($0, 2) }
      tolower($1) == "suites:" { $1 = ""; suites = substr($0, 2) }
      tolower($1) == "uris:" { $1 = ""; uris = substr($0, 2) }
      tolower($1) == "signed-by:" { $1 = ""; signed = substr($0, 2) }
      END { if (!found) flush() }
    ' "$f" | head -n 1
  done
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [ -e "$f" ] || continue
    awk -v suite="$suite" '
      $1 == "deb" {
        i = 2; signed = ""
        if ($2 ~ /^\[/) {
          while (i <= NF) { if ($i ~ /signed-by=/) { s = $i; sub(/.*signed-by=/, "", s); sub(/\]$/, "", s); signed = s }
                            if ($i ~ /\]$/) { i++; break } i++ }
        }
        if ($(i + 1) == suite) { print $i "|" signed; exit }
      }
    ' "$f" | head -n 1
  done
}

have_lavapipe() {
  ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1
}

version="$(installed_version)"
if [ "$codename" = bookworm ] && { [ -z "$version" ] || [ "$(major "$version")" -lt 25 ]; }; then
  source_line="$(mirror_of bookworm | head -n 1)"
  if [ -z "$source_line" ]; then
    echo "install-lavapipe: no apt source names the bookworm suite; cannot add bookworm-backports" >&2
    exit 1
  fi
  uri="${source_line%%|*}"
  signed="${source_line#*|}"
  list=/etc/apt/sources.list.d/traco-bookworm-backports.sources
  echo "install-lavapipe: Mesa's lavapipe from bookworm-backports (through $uri)"
  {
    echo "Types: deb"
    echo "URIs: $uri"
    echo "Suites: bookworm-backports"
    echo "Components: main"
    [ -n "$signed" ] && echo "Signed-By: $signed"
  } | $sudo tee "$list" >/dev/null
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq -t bookworm-backports mesa-vulkan-drivers >/dev/null
elif ! have_lavapipe; then
  echo "install-lavapipe: installing Mesa's lavapipe Vulkan driver (mesa-vulkan-drivers)"
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq mesa-vulkan-drivers >/dev/null
fi

version="$(installed_version)"
if ! have_lavapipe; then
  echo "install-lavapipe: no lavapipe driver after installing mesa-vulkan-drivers" >&2
  exit 1
fi
echo "install-lavapipe: mesa-vulkan-drivers ${version:-(not from a Debian package)}"
if [ -n "$version" ] && [ "$(major "$version")" -lt 25 ]; then
  echo "install-lavapipe: warning: Mesa $version is older than 25; the figures in docs/ were measured on 25" >&2
fi
