#!/usr/bin/env bash
# CI for deploy/: the container image, the Kubernetes manifests, the shell scripts.
#
#   bash scripts/ci-deploy.sh          (from .ci/run, after `cargo build --release --locked`)
#
# 1. shellcheck (Debian's package) on the shell scripts in deploy/slurm/ and scripts/*.sh.
# 2. deploy/k8s/*.yaml against the Kubernetes JSON schemas, offline, with kubernetes-validate
#    (PyPI) --strict, for Kubernetes 1.29 (the manifest needs backoffLimitPerIndex) and the
#    newest version it bundles; plus a control: a misspelt field must be rejected.
# 3. The container image, one of two ways, and it says which:
#    image:   builds deploy/k8s/Dockerfile for real with buildah (Debian's package, no daemon,
#             chroot isolation), on base images it makes here because Docker Hub is not
#             reachable from CI: debian:bookworm-slim from debootstrap, rust:1-bookworm from that
#             plus gcc and this machine's own Rust toolchain. Then, in the image:
#             `syncsweep run sweeps/paper.toml` (CPU engine: no Vulkan driver in the image)
#             must give the host binary's CSV (--engine cpu) byte for byte; the pod scripts of
#             deploy/k8s/indexed-job.yaml, run as Kubernetes would (/bin/sh -c, the manifest's
#             env, JOB_COMPLETION_INDEX 0..N-1, then the merge Job), must give the unsharded run
#             of deploy/slurm/example.toml byte for byte; and the build context buildah sent
#             must be exactly the file list of step "context" below.
#    context: when buildah cannot be installed or run here: copies exactly the files the
#             build context would hold (the repository less /.dockerignore, with Docker's
#             matching rules) and runs the Dockerfile's `cargo build --release --locked`
#             (--offline) on that copy, then compares its paper.toml rows as above.
# A check that fails makes the exit status 1. A part is skipped (with a message, exit 0) only
# when its tool cannot be installed or run here; the last lines sum up what ran.
#
# Environment: SYNCSWEEP (host binary, default target/release/syncsweep);
# CI_DEPLOY_CONTAINER=auto|image|context (auto: image if it can run, else context; image: a
# failure to set up buildah is a failure); CI_DEPLOY_TARGET_DIR (cargo target folder of the
# context build, default target/ci-deploy-context); DEBIAN_MIRROR (for debootstrap);
# CI_DEPLOY_KEEP=1 keeps the temporary folder; CI_DEPLOY_COLD=1 builds the image without the
# host's cargo cache (a full release build inside it). About 5 minutes with the image, most of it the
# release build inside it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
repo=$PWD
t0=$SECONDS

say() { echo "ci-deploy: [$((SECONDS - t0))s] $*"; }
results=()
failed=0
result() {                # result PART PASS|FAIL|SKIP DETAIL
  results+=("$1: $2 - $3")
  [ "$2" = FAIL ] && failed=1
  say "$1: $2 - $3"
}
why=""

bin=${SYNCSWEEP:-target/release/syncsweep}
[[ "$bin" == */* ]] || bin=$(command -v "$bin" || echo "$bin")
if [ ! -x "$bin" ]; then
  echo "ci-deploy: FAIL: host binary not found: $bin (run cargo build --release --locked first, or set SYNCSWEEP)" >&2
  exit 1
fi
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
container_mode=${CI_DEPLOY_CONTAINER:-auto}
case $container_mode in auto | image | context) ;; *)
  echo "ci-deploy: CI_DEPLOY_CONTAINER must be auto, image or context" >&2; exit 2 ;;
esac

work=$(mktemp -d "${TMPDIR:-/tmp}/ci-deploy.XXXXXX")
B=()                      # the buildah command with this run's private storage, once set up
mounts_under() {          # mounts_under DIR: the mount points at or under DIR, deepest first
  awk -v w="$1" '$5 == w || index($5, w "/") == 1 {print $5}' /proc/self/mountinfo | sort -r
}
cleanup() {
  local rc=$? m left
  set +e
  trap - EXIT INT TERM
  if [ ${#B[@]} -gt 0 ]; then
    "${B[@]}" rm --all >/dev/null 2>&1
    "${B[@]}" rmi --all --force >/dev/null 2>&1
  fi
  # Never delete through a mount (chroot isolation bind-mounts host folders while it runs):
  # unmount whatever is left under $work, deepest first, and keep the folder if that fails.
  mounts_under "$work" | while read -r m; do umount "$m" 2>/dev/null || umount -l "$m" 2>/dev/null; done
  left=$(mounts_under "$work")
  if [ -n "$left" ]; then
    echo "ci-deploy: note: mounts left under $work, not deleting it: $left" >&2
  elif [ "${CI_DEPLOY_KEEP:-0}" = 1 ]; then
    echo "ci-deploy: kept $work" >&2
  else
    rm -rf "$work"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

apt_updated=0
need() {                  # need PKG...: install missing Debian packages; else 1 with $why set
  local missing=() p
  for p in "$@"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" != 0 ]; then why="${missing[*]} not installed and not root"; return 1; fi
  if ! command -v apt-get >/dev/null 2>&1; then why="${missing[*]} not installed and no apt-get"; return 1; fi
  if [ $apt_updated = 0 ]; then apt-get update -qq >"$work/apt-update.log" 2>&1 || true; apt_updated=1; fi
  if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" \
      >"$work/apt.log" 2>&1; then
    why="apt-get install ${missing[*]} failed: $(tail -n 1 "$work/apt.log")"
    return 1
  fi
  say "installed ${missing[*]}"
}

# The build context by Docker's .dockerignore rules (moby/patternmatcher: patterns relative to
# the context root, cleaned; `*` and `?` stop at `/`, `**` spans folders; a pattern excludes a
# path when it matches the path or one of its parent folders; the last matching line wins, `!`
# lines re-include). Prints the files (and symlinks) it holds; with a second argument, copies
# them there.
cat > "$work/context.py" <<'PY'
import os, posixpath, re, shutil, sys

def compile_pattern(p):
    r, i = "^", 0
    while i < len(p):
        c = p[i]
        if c == "*":
            if i + 1 < len(p) and p[i + 1] == "*":
                i += 1
                if i + 1 < len(p) and p[i + 1] == "/":
                    i += 1
                r += ".*" if i + 1 == len(p) else "(.*/)?"
            else:
                r += "[^/]*"
        elif c == "?":
            r += "[^/]"
        elif c in ".+()|{}$":
            r += "\\" + c
        elif c == "\\":
            if i + 1 < len(p):
                i += 1
                r += "\\" + p[i]
            else:
                r += "\\\\"
        else:
            r += c
        i += 1
    return re.compile(r + "$")

def read_ignore(path):
    pats = []
    if not os.path.exists(path):
        return pats
    with open(path, encoding="utf-8-sig") as f:
        for line in f.read().splitlines():
            if line.startswith("#"):
                continue
            line = line.strip()
            if not line:
                continue
            excl = line.startswith("!")
            if excl:
                line = line[1:].strip()
            line = posixpath.normpath(line)
            if len(line) > 1 and line.startswith("/"):
                line = line[1:]
            pats.append((excl, compile_pattern(line)))
    return pats

def ignored(pats, rel):
    parents = rel.split("/")[:-1]
    matched = False
    for excl, rx in pats:
        if excl != matched:
            continue
        m = bool(rx.match(rel))
        if not m:
            m = any(rx.match("/".join(parents[:i + 1])) for i in range(len(parents)))
        if m:
            matched = not excl
    return matched

root = sys.argv[1]
dest = sys.argv[2] if len(sys.argv) > 2 else None
pats = read_ignore(os.path.join(root, ".dockerignore"))
can_prune = not any(excl for excl, _ in pats)
files = []
for d, dirs, names in os.walk(root):
    reld = os.path.relpath(d, root)
    reld = "" if reld == "." else reld + "/"
    keep = []
    for n in sorted(dirs):
        if os.path.islink(os.path.join(d, n)):
            names.append(n)
        elif not (can_prune and ignored(pats, reld + n)):
            keep.append(n)
            if dest and not ignored(pats, reld + n):
                os.makedirs(os.path.join(dest, reld + n), exist_ok=True)
    dirs[:] = keep
    for n in names:
        rel = reld + n
        if ignored(pats, rel):
            continue
        files.append(rel)
        if dest:
            target = os.path.join(dest, rel)
            os.makedirs(os.path.dirname(target), exist_ok=True)
            shutil.copy2(os.path.join(d, n), target, follow_symlinks=False)
for f in sorted(files):
    print(f)
PY

same_data() {             # same_data A B: the same header and rows (comment lines aside: the image's
                          # build has no git commit, and each run has its own run record)
  cmp -s <(grep -v '^#' "$1") <(grep -v '^#' "$2")
}

host_cpu_csv() {          # host_cpu_csv SWEEP OUT: the reference rows, CPU engine
  "$bin" run "$1" -o "$2" --engine cpu --quiet --force 2>>"$work/host-runs.log"
}

# ------------------------------------------------------------------ shellcheck ---
shellcheck_part() {
  local f files=()
  for f in deploy/slurm/* scripts/*.sh; do
    [ -f "$f" ] || continue
    if [[ $f == *.sh ]] || head -n 1 "$f" | grep -qE '^#!.*[/ ](ba|da)?sh([[:space:]]|$)'; then files+=("$f"); fi
  done
  if ! command -v shellcheck >/dev/null 2>&1 && ! need shellcheck; then
    result shellcheck SKIP "cannot install shellcheck ($why)"; return
  fi
  if shellcheck "${files[@]}" >"$work/shellcheck.log" 2>&1; then
    result shellcheck PASS "$(shellcheck --version | awk '/^version:/ {print "shellcheck " $2}'), no findings in ${files[*]}"
  else
    cat "$work/shellcheck.log"
    result shellcheck FAIL "findings above, in ${files[*]}"
  fi
}

# ---------------------------------------------------------------- k8s manifests ---
kv_version=1.37.0
py=""
k8s_part() {
  local v out n_docs n_pass f ok=1 yamls=(deploy/k8s/*.yaml)
  local python=python3
  if ! command -v python3 >/dev/null 2>&1 || ! python3 -m venv "$work/venv" >/dev/null 2>&1; then
    rm -rf "$work/venv"
    if need python3 python3-venv; then python=/usr/bin/python3; else
      result k8s-yaml SKIP "no Python venv ($why)"; return; fi
    if ! "$python" -m venv "$work/venv" >/dev/null 2>&1; then result k8s-yaml SKIP "python3 -m venv failed"; return; fi
  fi
  if ! "$work/venv/bin/pip" install -q "kubernetes-validate==$kv_version" >"$work/pip.log" 2>&1; then
    result k8s-yaml SKIP "cannot install kubernetes-validate from PyPI: $(tail -n 1 "$work/pip.log")"; return
  fi
  py=$work/venv/bin/python
  for f in "${yamls[@]}"; do
    n_docs=$("$py" -c 'import sys, yaml; print(sum(d is not None for d in yaml.safe_load_all(open(sys.argv[1]))))' "$f" 2>&1) \
      || { echo "$n_docs"; n_docs="(not YAML)"; }
    for v in 1.29.0 ""; do
      if out=$("$work/venv/bin/kubernetes-validate" --strict ${v:+-k "$v"} "$f" 2>&1); then
        n_pass=$(grep -c "passed for resource" <<<"$out" || true)
        if [ "$n_pass" != "$n_docs" ]; then
          echo "$out"; ok=0; say "k8s-yaml: $f: $n_pass of $n_docs objects reported valid"
        else
          say "k8s-yaml: $f: $n_docs objects valid against Kubernetes $(grep -o 'against version [0-9.]*' <<<"$out" | sed 's/against version //' | sort -u | tr '\n' ' ')(--strict)"
        fi
      else
        echo "$out"; ok=0
      fi
    done
  done
  # Control: the validator must reject an unknown field.
  sed 's/completionMode: Indexed/completionMod: Indexed/' deploy/k8s/indexed-job.yaml > "$work/typo.yaml"
  if "$work/venv/bin/kubernetes-validate" --strict "$work/typo.yaml" >"$work/typo.log" 2>&1; then
    cat "$work/typo.log"; ok=0; say "k8s-yaml: the validator accepted a misspelt field (completionMod)"
  fi
  if [ $ok = 1 ]; then
    result k8s-yaml PASS "kubernetes-validate $kv_version --strict: ${yamls[*]} valid for Kubernetes 1.29 and the newest bundled; a misspelt field is rejected"
  else
    result k8s-yaml FAIL "see above"
  fi
}

# ------------------------------------------------------------- container image ---
# Returns 0 (passed), 1 (a real failure) or 2 (buildah cannot be set up or run here; $why).
deb_img=localhost/syncsweep-ci/debian:bookworm-slim
rust_img=localhost/syncsweep-ci/rust:1-bookworm
img=localhost/syncsweep:ci
image_path() {
  local c m d sysroot cargo_home rootfs=$work/rootfs mirror=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
  local ts
  if [ "$(id -u)" != 0 ]; then why="not root (the base images are made with debootstrap)"; return 2; fi
  need buildah debootstrap || return 2
  sysroot=$(rustc --print sysroot 2>/dev/null || true)
  cargo_home=${CARGO_HOME:-$HOME/.cargo}
  if [ -z "$sysroot" ] || [ ! -x "$sysroot/bin/cargo" ]; then
    why="no Rust toolchain found (rustc --print sysroot) to put in the build image"; return 2
  fi

  # debian:bookworm-slim stand-in: debootstrap minbase, the official image's apt sources.
  ts=$SECONDS
  if ! debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >"$work/debootstrap.log" 2>&1; then
    why="debootstrap bookworm from $mirror failed: $(tail -n 1 "$work/debootstrap.log")"; return 2
  fi
  if [ -n "$(mounts_under "$rootfs")" ]; then  # never delete through a mount debootstrap left
    why="debootstrap left mounts under $rootfs: $(mounts_under "$rootfs" | tr '\n' ' ')"; return 2
  fi
  rm -f "$rootfs/etc/apt/sources.list"
  cat > "$rootfs/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $mirror
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: ${mirror%/debian}/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  rm -rf "${rootfs:?}"/var/cache/apt/archives/*.deb "${rootfs:?}"/var/lib/apt/lists/* "${rootfs:?}"/dev/*
  tar -C "$rootfs" -cf "$work/rootfs.tar" . && rm -rf "$rootfs"
  # Storage: overlay, else vfs; the probe is running `true` in the new base image.
  why=""
  for d in overlay vfs; do
    B=(buildah --root "$work/storage-$d" --runroot "$work/runroot-$d" --storage-driver "$d")
    if c=$("${B[@]}" from -q scratch 2>"$work/buildah.err") \
        && "${B[@]}" add -q "$c" "$work/rootfs.tar" / >/dev/null 2>>"$work/buildah.err" \
        && "${B[@]}" config --env PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
             --cmd bash "$c" 2>>"$work/buildah.err" \
        && "${B[@]}" commit -q --rm "$c" "$deb_img" >/dev/null 2>>"$work/buildah.err" \
        && c=$("${B[@]}" from -q "$deb_img" 2>>"$work/buildah.err") \
        && "${B[@]}" run --isolation chroot "$c" -- true 2>>"$work/buildah.err"; then
      "${B[@]}" rm "$c" >/dev/null
      break
    fi
    why="${why:+$why; }buildah cannot run a container here (storage $d: $(tail -n 1 "$work/buildah.err"))"
    "${B[@]}" rm --all >/dev/null 2>&1; "${B[@]}" rmi --all --force >/dev/null 2>&1
    B=()
  done
  [ ${#B[@]} -gt 0 ] || return 2
  say "image: $("${B[@]}" version | awk '/^Version:/ {print "buildah " $2}'), storage $d, chroot isolation; base $deb_img from debootstrap ($((SECONDS - ts)) s)"

  # rust:1-bookworm stand-in: that plus gcc (the linker) and this machine's Rust toolchain.
  # The CA bundle is the host's, so that cargo reaches crates.io through CI's network as the
  # host does.
  ts=$SECONDS
  c=$("${B[@]}" from -q "$deb_img")
  if ! "${B[@]}" run --isolation chroot "$c" -- sh -c 'apt-get update -qq \
      && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends ca-certificates gcc libc6-dev \
      && rm -rf /var/lib/apt/lists/*' >"$work/rust-image.log" 2>&1; then
    why="apt-get in the base image failed: $(tail -n 1 "$work/rust-image.log")"; return 2
  fi
  [ -f /etc/ssl/certs/ca-certificates.crt ] && "${B[@]}" copy -q "$c" /etc/ssl/certs/ca-certificates.crt /etc/ssl/certs/ >/dev/null
  "${B[@]}" copy -q "$c" "$sysroot/bin" /usr/local/rust/bin >/dev/null
  "${B[@]}" copy -q "$c" "$sysroot/lib" /usr/local/rust/lib >/dev/null
  # CARGO_HOME at the host's path, so that the host's registry (mounted below) gives every
  # dependency the same source path and cargo finds the host's build of it fresh.
  "${B[@]}" config --env CARGO_HOME="$cargo_home" \
    --env PATH=/usr/local/rust/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin "$c"
  "${B[@]}" commit -q --rm "$c" "$rust_img" >/dev/null
  say "image: base $rust_img with $("$sysroot/bin/rustc" --version) ($((SECONDS - ts)) s)"

  # The Dockerfile itself, as a user builds it (only the base images substituted). Its
  # `cargo build` runs with a warm cache, as a builder's cache mount would give it: a copy of
  # the host's target/release at /src/target and the host's cargo registry, so that what the
  # host compiled from the same sources and lock file is fresh, and cargo compiles only what
  # differs (a file missing from the build context, for one). CI_DEPLOY_COLD=1 builds with
  # neither.
  ts=$SECONDS
  local vols=()
  if [ "${CI_DEPLOY_COLD:-0}" != 1 ] && [ -d "$repo/target/release/deps" ] && [ -d "$cargo_home/registry" ]; then
    mkdir -p "$work/target-cache"
    cp -a --reflink=auto "$repo/target/release" "$work/target-cache/release"
    vols=(-v "$work/target-cache:/src/target" -v "$cargo_home/registry:$cargo_home/registry")
    # The build script records the commit and watches the git folder's HEAD and index (at
    # their absolute paths): mounted read-only where they are, they read as unchanged, so the
    # image's binary records the commit it was built from and nothing compiles again.
    local g
    for g in $( (git -C "$repo" rev-parse --absolute-git-dir
                 git -C "$repo" rev-parse --path-format=absolute --git-common-dir) 2>/dev/null | sort -u); do
      [ -d "$g" ] && vols+=(-v "$g:$g:ro")
    done
    say "image: cargo inside starts from a copy of the host's target/release and registry ($(du -sh "$work/target-cache" | cut -f1), $((SECONDS - ts)) s)"
  fi
  say "image: buildah bud -f deploy/k8s/Dockerfile . (log: cargo inside) ..."
  if ! timeout 2400 "${B[@]}" bud --isolation chroot --pull=never "${vols[@]}" \
      --build-arg RUST_IMAGE="$rust_img" --build-arg RUNTIME_IMAGE="$deb_img" \
      -f deploy/k8s/Dockerfile -t "$img" . >"$work/bud.log" 2>&1; then
    tail -n 40 "$work/bud.log"
    why="buildah bud -f deploy/k8s/Dockerfile failed (log above)"; return 1
  fi
  say "image: built $img ($("${B[@]}" images --format '{{.Size}}' "$img")) in $((SECONDS - ts)) s; cargo compiled $(grep -c '^ *Compiling' "$work/bud.log" || true) crates ($(grep '^ *Compiling' "$work/bud.log" | awk '{print $2}' | tr '\n' ' ')); $(grep -m1 'Finished' "$work/bud.log" | sed 's/^ *//')"

  # syncsweep run sweeps/paper.toml in the image == the host binary's rows.
  c=$("${B[@]}" from -q "$img")
  if ! "${B[@]}" run --isolation chroot --workingdir /usr/local/share/syncsweep "$c" -- \
      syncsweep run sweeps/paper.toml >"$work/image-paper.csv" 2>"$work/image-paper.err"; then
    cat "$work/image-paper.err"; why="syncsweep run sweeps/paper.toml failed in the image"; return 1
  fi
  host_cpu_csv sweeps/paper.toml "$work/host-paper.csv"
  if ! same_data "$work/image-paper.csv" "$work/host-paper.csv"; then
    diff "$work/host-paper.csv" "$work/image-paper.csv" | head -n 20
    why="the image's rows of sweeps/paper.toml differ from the host binary's"; return 1
  fi
  say "image: syncsweep run sweeps/paper.toml in the image: $(grep -c '^[0-9]' "$work/image-paper.csv") rows, byte for byte the host binary's (--engine cpu); the image said: $(grep -m1 '^engine:' "$work/image-paper.err" | cut -c1-60)..."

  # The pod scripts of the manifest, in the image, as Kubernetes runs them.
  if [ -z "$py" ]; then
    say "image: pod scripts not run (no Python with PyYAML: the k8s-yaml part was skipped)"
  else
    k8s_pods || return 1
  fi

  # The build context buildah used == the list the context path copies.
  printf 'FROM scratch\nCOPY . /ctx\n' > "$work/context.Containerfile"
  if ! "${B[@]}" bud --isolation chroot --pull=never -f "$work/context.Containerfile" -t localhost/syncsweep-ci/context . \
      >"$work/context-bud.log" 2>&1; then
    tail -n 20 "$work/context-bud.log"; why="could not build the context listing image"; return 1
  fi
  c=$("${B[@]}" from -q localhost/syncsweep-ci/context)
  m=$("${B[@]}" mount "$c")
  (cd "$m/ctx" && find . \( -type f -o -type l \) | sed 's|^\./||' | LC_ALL=C sort) > "$work/context-buildah.txt"
  "${B[@]}" umount "$c" >/dev/null
  python3 "$work/context.py" "$repo" | LC_ALL=C sort > "$work/context-py.txt"
  if ! cmp -s "$work/context-buildah.txt" "$work/context-py.txt"; then
    diff "$work/context-buildah.txt" "$work/context-py.txt" | head -n 20
    why="the build context buildah used differs from the context path's list (< buildah, > list)"; return 1
  fi
  say "image: the build context ($(wc -l < "$work/context-py.txt") files) is exactly the context path's list"
  return 0
}

k8s_pods() {              # k8s_pods: run indexed-job.yaml's pod scripts in the image, a container each
  local c k n spec=$work/pods envs=() eargs=() line rc
  mkdir -p "$spec" "$work/k8s/runs" "$work/k8s/sweep"
  # command + args and env of each Job's container; completions.
  "$py" - deploy/k8s/indexed-job.yaml "$spec" <<'PY' || { why="cannot read the Jobs of indexed-job.yaml"; return 1; }
import sys, yaml
docs = [d for d in yaml.safe_load_all(open(sys.argv[1])) if d]
jobs = {d["metadata"]["name"]: d for d in docs if d["kind"] == "Job"}
for name, d in jobs.items():
    spec = d["spec"]
    (ctr,) = spec["template"]["spec"]["containers"]
    cmd = ctr["command"] + ctr.get("args", [])
    assert cmd[:2] == ["/bin/sh", "-c"] and len(cmd) == 3, cmd
    open(f"{sys.argv[2]}/{name}.sh", "w").write(cmd[2])
    with open(f"{sys.argv[2]}/{name}.env", "w") as f:
        for e in ctr.get("env", []):
            f.write(f"{e['name']}={e['value']}\n")
    if spec.get("completionMode") == "Indexed":
        open(f"{sys.argv[2]}/completions", "w").write(str(spec["completions"]))
        open(f"{sys.argv[2]}/indexed", "w").write(name)
PY
  local job merge sweep_file run
  job=$(cat "$spec/indexed"); merge=syncsweep-merge
  n=$(cat "$spec/completions")
  sweep_file=$(sed -n 's/^SWEEP_FILE=//p' "$spec/$job.env")
  run=$(sed -n 's/^RUN=//p' "$spec/$job.env")
  grep -qx "SYNCSWEEP_SHARDS=$n" "$spec/$job.env" || { why="$job: SYNCSWEEP_SHARDS != completions ($n)"; return 1; }
  cp "deploy/slurm/$sweep_file" "$work/k8s/sweep/"   # = kubectl create configmap --from-file
  mapfile -t envs < "$spec/$job.env"
  for ((k = 0; k < n; k++)); do
    eargs=()
    for line in "${envs[@]}" "JOB_COMPLETION_INDEX=$k"; do eargs+=(-e "$line"); done
    rc=0
    c=$("${B[@]}" from -q "$img")
    "${B[@]}" run --isolation chroot "${eargs[@]}" -v "$work/k8s/runs:/runs" -v "$work/k8s/sweep:/sweep:ro" \
      "$c" -- /bin/sh -c "$(cat "$spec/$job.sh")" >>"$work/k8s/pods.log" 2>&1 || rc=$?
    if [ $rc != 0 ]; then cat "$work/k8s/pods.log"; why="pod $job-$k exited $rc"; return 1; fi
  done
  mapfile -t envs < "$spec/$merge.env"
  eargs=()
  for line in "${envs[@]}"; do eargs+=(-e "$line"); done
  rc=0
  c=$("${B[@]}" from -q "$img")
  timeout 120 "${B[@]}" run --isolation chroot "${eargs[@]}" -v "$work/k8s/runs:/runs" \
    "$c" -- /bin/sh -c "$(cat "$spec/$merge.sh")" >"$work/k8s/merge.log" 2>&1 || rc=$?
  if [ $rc != 0 ]; then cat "$work/k8s/pods.log" "$work/k8s/merge.log"; why="the merge pod exited $rc"; return 1; fi
  host_cpu_csv "deploy/slurm/$sweep_file" "$work/k8s/one.csv"
  if ! same_data "$work/k8s/runs/$run/all.csv" "$work/k8s/one.csv"; then
    cat "$work/k8s/merge.log"
    why="the pods' merged CSV differs from the unsharded run of deploy/slurm/$sweep_file"; return 1
  fi
  for ((k = 0; k < n; k++)); do
    [ "$(cat "$work/k8s/runs/$run/logs/shard-$k.exit")" = 0 ] || { why="shard-$k.exit is not 0"; return 1; }
  done
  say "image: the $n pods of Job $job and the $merge pod (indexed-job.yaml's scripts, /bin/sh -c, its env) ran in the image: $(head -n 1 "$work/k8s/merge.log")"
  say "image: their all.csv is byte for byte the unsharded run of deploy/slurm/$sweep_file ($(grep -c '^[0-9]' "$work/k8s/one.csv") rows)"
}

context_path() {          # 0 passed, 1 failed
  local ctx=$work/context target=${CI_DEPLOY_TARGET_DIR:-$repo/target/ci-deploy-context} ts=$SECONDS
  mkdir -p "$ctx"
  python3 "$work/context.py" "$repo" "$ctx" > "$work/context-py.txt"
  say "context: copied the build context by /.dockerignore: $(wc -l < "$work/context-py.txt") files, $(du -sh "$ctx" | cut -f1)"
  if ! (cd "$ctx" && CARGO_TARGET_DIR=$target cargo build --release --locked --offline --bin syncsweep) \
      >"$work/context-build.log" 2>&1; then
    tail -n 40 "$work/context-build.log"
    why="cargo build --release --locked --offline --bin syncsweep fails on the build context"; return 1
  fi
  say "context: cargo build --release --locked --offline --bin syncsweep on it: ok in $((SECONDS - ts)) s (target $target)"
  "$target/release/syncsweep" run sweeps/paper.toml -o "$work/context-paper.csv" --engine cpu --quiet 2>>"$work/host-runs.log"
  host_cpu_csv sweeps/paper.toml "$work/host-paper.csv"
  if ! same_data "$work/context-paper.csv" "$work/host-paper.csv"; then
    diff "$work/host-paper.csv" "$work/context-paper.csv" | head -n 20
    why="the context build's rows of sweeps/paper.toml differ from the host binary's"; return 1
  fi
  say "context: its rows of sweeps/paper.toml are byte for byte the host binary's (--engine cpu)"
}

container_part() {
  local rc=0
  why=""
  [ "$container_mode" = context ] && why="CI_DEPLOY_CONTAINER=context"
  if [ "$container_mode" != context ]; then
    image_path || rc=$?
    case $rc in
      0) result container PASS "path=image: built deploy/k8s/Dockerfile with buildah, ran it (paper.toml rows, the k8s pod scripts)"; return ;;
      1) result container FAIL "path=image: $why"; return ;;
    esac
    if [ "$container_mode" = image ]; then result container FAIL "path=image required, but: $why"; return; fi
    say "container: cannot build the image here ($why); building the build context instead"
    if [ ${#B[@]} -gt 0 ]; then "${B[@]}" rm --all >/dev/null 2>&1; fi
  fi
  if context_path; then
    result container PASS "path=context (no image built${why:+: $why}): the .dockerignore'd context builds with cargo --locked --offline and gives the host's rows"
  else
    result container FAIL "path=context: $why"
  fi
}

say "host binary $bin ($("$bin" --version))"
shellcheck_part
k8s_part
container_part
echo "ci-deploy: summary after $((SECONDS - t0)) s:"
for r in "${results[@]}"; do echo "ci-deploy:   $r"; done
if [ $failed != 0 ]; then echo "ci-deploy: FAIL"; exit 1; fi
echo "ci-deploy: PASS"
