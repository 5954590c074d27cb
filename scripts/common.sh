# Shared by scripts/demo and scripts/test: install what is missing, build into an ignored workspace.
# Sourced, not run. Debian 12 (bookworm) with ROS 1 from Debian's own packages.

SP_REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The catkin workspace lies outside the package tree (one per clone), so rosrun and rospack never crawl into it.
SP_WS="${SP_WORKSPACE:-${XDG_CACHE_HOME:-$HOME/.cache}/substation_perception/ws-$(printf %s "$SP_REPO" | cksum | cut -d' ' -f1)}"
# pyenv's python3 may come first on PATH; catkin, pluginlib and rostest need Debian's.
export PATH=/usr/bin:/bin:$PATH

sp_install_deps() {
  local wanted=() missing=() pkg
  mapfile -t wanted < <(grep -v '^\s*#' "$SP_REPO/scripts/debian-packages.txt" | sed 's/\s.*//' | grep -v '^$')
  wanted+=("$@")
  for pkg in "${wanted[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "[substation_perception] installing ${#missing[@]} missing Debian packages: ${missing[*]}"
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "run as root, or install: ${missing[*]}" >&2; return 1; }
    sudo=sudo
  fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

sp_build() {
  [ -d "$SP_REPO/.workspace" ] &&
    echo "[substation_perception] $SP_REPO/.workspace is an old workspace inside the package (rosrun crawls into it" \
         "and warns of a file system loop): it is no longer used, remove it" >&2
  mkdir -p "$SP_WS/src"
  ln -sfn "$SP_REPO" "$SP_WS/src/substation_perception"
  echo "[substation_perception] building in $SP_WS"
  (cd "$SP_WS" && catkin_make -j"${SP_JOBS:-2}" -DCMAKE_BUILD_TYPE=Release -DCATKIN_ENABLE_TESTING=ON \
     -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 \
     -Dsubstation_perception_WERROR="${SP_WERROR:-OFF}" "$@") || return 1
}

sp_env() {
  # Debian's env hooks read unset variables: no `set -u` before this.
  # shellcheck disable=SC1091
  source "$SP_WS/devel/setup.bash"
  export ROS_HOSTNAME=localhost
  export ROS_MASTER_URI="${ROS_MASTER_URI:-http://localhost:11311}"
  export ROS_LOG_DIR="$SP_WS/log"
  mkdir -p "$ROS_LOG_DIR"
}
