# generated from navstrat_sim/env-hooks/50.navstrat_venv.sh.em
# The workspace's nodes run under the project's venv (see catkin_make
# -DPYTHON_EXECUTABLE); this makes `python3` in a sourced shell the same one.
@[if DEVELSPACE]@
NAVSTRAT_VENV="@(CMAKE_CURRENT_SOURCE_DIR)/../../../.venv"
@[else]@
NAVSTRAT_VENV="@(CMAKE_INSTALL_PREFIX)/../.venv"
@[end if]@
if [ -d "$NAVSTRAT_VENV/bin" ]; then
  NAVSTRAT_VENV="$(cd "$NAVSTRAT_VENV" && pwd)"
  case ":$PATH:" in *":$NAVSTRAT_VENV/bin:"*) ;; *) PATH="$NAVSTRAT_VENV/bin:$PATH"; export PATH ;; esac
  export NAVSTRAT_VENV
fi
