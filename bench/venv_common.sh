# venv_common.sh: sourced by the bench venv scripts (torch_venv.sh, mesh_venv.sh): makes a Python
# virtual environment with an up-to-date pip, installing Debian's python3-venv first where the
# interpreter lacks venv/ensurepip (a fresh Debian 12) and we are root with apt-get.
# Usage: make_venv TAG VENV_DIR [PYTHON]   (TAG prefixes the messages)
make_venv() {
    local tag=$1 venv=$2 python=${3:-python3}
    if ! "$python" -c "import venv, ensurepip" 2>/dev/null; then
        if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
            apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null
        else
            echo "$tag: $python lacks venv/ensurepip (Debian: apt-get install python3-venv)" >&2
            return 1
        fi
    fi
    "$python" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --upgrade pip
}
