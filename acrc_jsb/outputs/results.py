"""Writing a run's outputs: timeseries CSVs, ``metrics.json`` and figures, all or nothing.

Everything is written into a temporary folder beside the destination and moved into place only
when complete, so an existing output folder is never replaced by a partial result.
"""
from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import re
import shutil
import sys
import tempfile
from pathlib import Path

from . import plotting
from ..errors import OutputError
from .metrics import summarize


def strict(x):
    """``x`` with every NaN and infinity replaced by None, so that strict JSON parsers read it."""
    if isinstance(x, dict):
        return {k: strict(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [strict(v) for v in x]
    if isinstance(x, complex):
        return {"re": strict(x.real), "im": strict(x.imag)}
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if hasattr(x, "item") and not isinstance(x, (str, bytes)):     # numpy scalars
        return strict(x.item())
    return x


def dumps(doc):
    """Strict JSON text (no NaN, no infinity), indented."""
    return json.dumps(strict(doc), indent=2, allow_nan=False) + "\n"


PART_SUFFIX = ".acrc-part"       # replace_file's temporary file: ".NAME." + mkstemp's 8 characters + this


def part_of_file(p):
    """The name of the file whose :func:`replace_file` temporary ``p`` is named as, or None."""
    import re

    m = re.fullmatch(r"\.(.+)\.[a-z0-9_]{8}" + re.escape(PART_SUFFIX), Path(p).name)   # mkstemp's letters
    return m.group(1) if m else None


def is_part_file(p):
    """Whether ``p`` is named as :func:`replace_file`'s temporary file is."""
    return part_of_file(p) is not None


def clean_parts(folder, names):
    """Remove :func:`replace_file`'s temporary files in ``folder`` (a study's, whose lock this process
    holds: no writer of this tool is writing there) of the files ``names`` (glob patterns: what the
    study writes there) that a process killed as it wrote left behind; return them. Regular files
    only; nothing else is touched (a user's ``.notes.txt.abcdefgh.acrc-part`` is the user's)."""
    import fnmatch

    cleaned = []
    for p in sorted(Path(folder).iterdir()):
        of = part_of_file(p)
        if of is not None and any(fnmatch.fnmatchcase(of, n) for n in names) and p.is_file() and not p.is_symlink():
            p.unlink(missing_ok=True)
            cleaned.append(p)
    return cleaned


_STAGED = []        # the files of the one_set being written: [(temporary, path)], renamed at its end


@contextlib.contextmanager
def one_set():
    """Within the block, every :func:`replace_file` writes its temporary file and waits; at the
    block's end all are renamed into place together, or, where the block raised (a full disk on the
    third figure), all are removed: the files a study writes as one set (its summaries and figures)
    are all new or all as they were, never a new table beside an old figure."""
    staged = []
    _STAGED.append(staged)
    try:
        yield
    except BaseException:
        for tmp, _ in staged:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        raise
    finally:
        _STAGED.remove(staged)
    done = 0
    try:
        for _, path in staged:           # what no rename can replace (a folder made at the name meanwhile):
            if path.is_dir() and not path.is_symlink():      # found before any is renamed, so none is
                raise IsADirectoryError(errno.EISDIR, "is a folder, which no file replaces", str(path))
        for tmp, path in staged:
            os.replace(tmp, path)
            done += 1
    except OSError as exc:               # the temporary files not renamed are removed; the error names the file
        for tmp, _ in staged[done:]:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        if exc.filename is None or str(exc.filename) in {str(t) for t, _ in staged}:
            exc.filename, exc.filename2 = str(staged[min(done, len(staged) - 1)][1]), None
        raise


def replace_file(path, write):
    """Write the file ``path`` as ``write(tmp)`` writes a new temporary file beside it (created
    exclusively, under a name of its own), then rename that over ``path``: never half-written, and
    never through a symbolic link or onto another file at ``path`` (the rename replaces the link
    itself). The file follows the umask, as one opened for writing would."""
    path = Path(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=PART_SUFFIX, dir=path.parent)
        os.close(fd)
        os.chmod(tmp, 0o666 & ~_umask())
        write(Path(tmp))
        if _STAGED:                      # one of a set: renamed with the others (one_set)
            _STAGED[-1].append((tmp, path))
        else:
            os.replace(tmp, path)
    except BaseException as exc:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        if isinstance(exc, OSError) and (exc.filename is None or str(exc.filename) == str(tmp)):
            exc.filename, exc.filename2 = str(path), None      # the file given, not the temporary one
        raise
    return path


def replace_text(path, text):
    """:func:`replace_file` with a text (UTF-8)."""
    return replace_file(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def replace_figure(path, fig):
    """:func:`replace_file` with a matplotlib figure, in the format its name says."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    return replace_file(path, lambda tmp: fig.savefig(tmp, format=fmt))


def write_json(path, doc):
    """Write ``doc`` as strict JSON, atomically (a temporary file renamed into place)."""
    return replace_text(path, dumps(doc))


MARKER = ".acrc-jsb"          # in every folder this tool writes: what --force may replace


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _what_is(path):
    """What a path that is not a folder is, in words."""
    import stat

    mode = os.stat(path).st_mode
    return ("a file" if stat.S_ISREG(mode) else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else
            "a pipe" if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode) else "not a folder")


def link_words(link, option="--out"):
    """What to say of an output path that is a symbolic link: give the folder it names, where it
    names one; say what it names otherwise (a file, nothing), which no advice to follow it would
    mend."""
    target = os.path.realpath(link)
    if Path(target).is_dir():
        return f"is a symbolic link; give the folder it names, {target!r}, or another {option}"
    what = _what_is(Path(target)) if Path(target).exists() else "nothing"
    return f"is a symbolic link; it names {target!r}, which is {what}, no folder; give another {option}"


def dangling_parent(path):
    """The first of ``path``'s parents (or itself) that is a symbolic link to nothing, or None: a
    folder cannot be made through it, and the system says only "File exists"."""
    return next((p for p in [Path(path), *Path(path).parents] if p.is_symlink() and not p.exists()), None)


def refuse_dangling_parent(path, out):
    """The one-line refusal of an ``--out`` (``out``) whose folder ``path`` would be made through a
    symbolic link to nothing (:func:`dangling_parent`); nothing where there is none."""
    dangling = dangling_parent(path)
    if dangling is not None:
        raise OutputError(f"{dangling}: --out = {str(out)!r}: is a symbolic link to nothing ({os.readlink(dangling)!r}), "
                          "so no folder can be made through it (nothing was run)")


def written_by_us(folder):
    """True where ``folder`` holds this tool's marker (a run, a sweep, an evaluation): a file, as the
    tool writes it, never a link to one (:func:`marker_not_a_file`)."""
    marker = Path(folder) / MARKER
    return marker.is_file() and not marker.is_symlink()


def marker_not_a_file(folder):
    """What stands at the marker's name in ``folder`` where it is no file this tool writes, in words
    ("a symbolic link", "a folder", "a pipe"), or None (no marker, or a plain file): a folder with such
    a thing is no folder of the tool's, whatever a link points at."""
    marker = Path(folder) / MARKER
    if marker.is_symlink():
        return "a symbolic link"
    if marker.is_dir():
        return "a folder"
    if not marker.exists() or marker.is_file():
        return None
    return _what_is(marker)


def _digest(path):
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def mark(folder, kind, digests=()):
    """Mark ``folder`` as written by this tool (what ``--force`` may replace later), with the
    names of what is in it now: what it wrote, so that a file added later is known as the user's;
    and the SHA-256 of the files named in ``digests``, so that one replaced since is known too."""
    from .. import __version__

    files = sorted(p.name for p in Path(folder).iterdir() if p.name != MARKER and not is_part_file(p))
    doc = {"tool": "acrc-jsb", "version": __version__, "kind": kind, "files": files}
    if digests:
        doc["sha256"] = {name: _digest(Path(folder) / name) for name in digests}
    replace_text(Path(folder) / MARKER, json.dumps(doc) + "\n")


def read_json(path):
    """The JSON document in the file ``path``, or None where there is none to read: no such file,
    one that cannot be read, not UTF-8, not JSON, or nested beyond what Python's decoder recurses
    into (a marker or a --json file someone edited is never a traceback)."""
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):     # (UnicodeDecodeError is a ValueError)
        return None


def _marker(folder):
    """The folder's marker as a table, or an empty one where it cannot be read as one."""
    doc = read_json(Path(folder) / MARKER)
    return doc if isinstance(doc, dict) else {}


def written_as_marked(folder, name):
    """Whether file ``name`` in ``folder`` is, byte for byte, the one the folder's marker recorded."""
    sha = _marker(folder).get("sha256")
    recorded = sha.get(name) if isinstance(sha, dict) else None
    try:
        return isinstance(recorded, str) and recorded == _digest(Path(folder) / name)
    except OSError:
        return False


def marker_files(folder):
    """The names the marker says this tool wrote, or None (a marker from before it said)."""
    files = _marker(folder).get("files")
    return set(files) if isinstance(files, list) and all(isinstance(f, str) for f in files) else None


def marker_kind(folder):
    """What wrote ``folder`` (``run``, ``sweep``, ...) by its marker; None without one, or with one
    that is not this tool's (unreadable, torn, another tool's)."""
    if marker_not_a_file(folder):
        return None
    doc = _marker(folder)
    return doc.get("kind") if doc.get("tool") == "acrc-jsb" else None


def check_not_reproduce_part(out, force):
    """Refuse ``--force`` onto a folder an ``acrc-jsb reproduce`` wrote inside its own (a case, its
    suite) while that reproduce's claims.md, which judges it, is there: replaced alone, it would
    leave the claims beside other numbers. ``reproduce --force`` replaces them together."""
    out = out_path(out)
    parent = out.parent
    if force and out.exists() and marker_kind(parent) == "reproduce" and out.name in (marker_files(parent) or ()) \
            and (parent / "claims.md").is_file():
        raise OutputError(f"{out}: --force: is the {out.name} of the acrc-jsb reproduce in {parent}, whose claims.md "
                          "judges it; replaced alone it would leave those claims beside other numbers: rerun "
                          "acrc-jsb reproduce --force there, or give another --out (nothing was run)")


# what a run writes, all of which its --force replaces (anything else in the folder is the user's)


RUN_WRITES = re.compile(r"metrics\.json|report\.html|timeseries_.+\.csv|[^/]+\.png")   # the names a run writes


def _not_run_outputs(folder):
    """What is in a run's folder that the run did not write: anything its marker does not list (all
    of it, where the marker lists nothing: edited, or from a version before it listed), anything
    at a name no run writes even where the marker lists it (an edited marker listing notes.txt
    took the user's file for the run's), and any folder or link, even at a listed name (a run writes
    files of its own only: a user's symbolic or hard link put at report.html was removed)."""
    listed = marker_files(folder) or set()
    return sorted(p.name for p in Path(folder).iterdir() if p.name != MARKER and (
        p.name not in listed or not RUN_WRITES.fullmatch(p.name) or (p.is_dir() and not p.is_symlink())
        or _linked(p)))


def _linked(path):
    """Why ``path`` is no file a run wrote though its name is one (a user's link put in its place),
    or "": a symbolic link, a hard link (a second name of another file; a run's files have one), or
    no regular file at all (a named pipe, a socket, a device: a run writes regular files)."""
    try:
        st = os.lstat(path)
    except OSError:
        return ""
    import stat

    if stat.S_ISLNK(st.st_mode):
        return "a symbolic link"
    if stat.S_ISREG(st.st_mode) and st.st_nlink > 1:
        return f"a hard link ({st.st_nlink} names for one file)"
    if not stat.S_ISREG(st.st_mode) and not stat.S_ISDIR(st.st_mode):     # a pipe, a socket, a device
        return _what_is(path)
    return ""


NAME_MAX_BYTES = 255       # a name in a folder, on the file systems this runs on (ext4, xfs, tmpfs, APFS)
NAME_SPARE_BYTES = 40      # what the tool adds beside a name: .NAME.acrc-tmp-<pid>-XXXXXXXX, NAME.partial.kept-<time>


PATH_MAX_BYTES = 4096      # a whole path, on Linux (PATH_MAX)


# .NAME.lock, .NAME.acrc-tmp-<pid>-XXXX, .NAME.acrc-old-<pid>: what the tool keeps beside NAME
KEPT_NAME = r"\..+\.(lock|acrc-tmp-\d+-.*|acrc-old-\d+)"


def nothing_to_replace(path, kind="folder"):
    """Why a ``--force`` onto ``path`` has nothing to replace ("does not exist", "is empty": a folder
    with nothing in it), or "" where something is there (anything in the way, a file or a link, and a
    folder that cannot be listed, is the checks' to name)."""
    p = Path(path)
    try:
        if not os.path.lexists(p):
            return "does not exist"
        return "is empty" if kind == "folder" and p.is_dir() and not p.is_symlink() and not any(p.iterdir()) else ""
    except OSError:
        return ""


def warn_force_changes_nothing(path, what="folder", also=()):
    """``--force`` where there is nothing to replace (:func:`nothing_to_replace`): accepted, and said
    to change nothing. ``also``: the other (path, what) the same ``--force`` replaces in that command
    (margins' --out and --json): said only where none has anything, once."""
    every = [(Path(path), what), *((Path(p), k) for p, k in also)]
    states = [nothing_to_replace(p, k) for p, k in every]
    if not all(states):
        return
    key = frozenset(str(p) for p, _ in every)
    if key in _FORCE_SAID:
        return
    _FORCE_SAID.add(key)
    others = "".join(f", and {p} {st}" for (p, _), st in zip(every[1:], states[1:]))
    print(f"acrc-jsb: warning: --force: {every[0][0]} {states[0]}{others}, so there is nothing to replace and "
          "giving it changes nothing", file=sys.stderr)


_FORCE_SAID = set()     # the --force warnings said in this process (one per set of paths)


def check_name(path, field="--out"):
    """Refuse a path with a name too long for the file system (with room for what is added to it),
    or a whole path too long for the system, with room for the names written inside it."""
    path = Path(path)
    if "\x00" in str(path):
        raise OutputError(f"{field} = {str(path)!r}: holds a NUL character, which no file name may hold (nothing was "
                          "run or written)")
    import re

    if field == "--out" and re.fullmatch(KEPT_NAME, path.name):
        raise OutputError(f"{path}: {field} = {str(path)!r}: is a name acrc-jsb gives what it keeps beside a folder "
                          "(its lock, a run's temporary or replaced folder), which a later run would take for its "
                          "own and remove; give another name (nothing was run or written)")
    total = len(os.fsencode(os.path.abspath(path)))
    if total > PATH_MAX_BYTES - 2 * NAME_SPARE_BYTES:
        raise OutputError(f"{str(path)[:80]}...: {field}: the path is {total} bytes long; at most "
                          f"{PATH_MAX_BYTES - 2 * NAME_SPARE_BYTES} are allowed (the system's {PATH_MAX_BYTES}, less "
                          "room for the files written in it) (nothing was run or written)")
    for i, part in enumerate(path.parts):
        n = len(os.fsencode(part))
        room = NAME_MAX_BYTES - (NAME_SPARE_BYTES if i == len(path.parts) - 1 else 0)
        if n > room:
            raise OutputError(f"{str(path)[:80]}...: {field}: the name {part[:40]!r}... is {n} bytes long; at most "
                              f"{room} are allowed ({NAME_MAX_BYTES} per name on the file system"
                              f"{f', less {NAME_SPARE_BYTES} for what a run adds beside it' if room < NAME_MAX_BYTES else ''})"
                              " (nothing was run or written)")


def out_path(path):
    """``--out`` as the folder it names: with a '..' after a folder that does not exist yet
    (``new/../o2``) the system cannot look it up, so it would pass for absent while ``o2`` is there;
    such a path is taken lexically, as the shell's user reads it. A relative path whose first name
    starts with '~' (a folder called '~', quoted past the shell) is made absolute: pandas and others
    would read it as the home folder and write outside the folder claimed."""
    p = Path(path)
    if str(p) in ("", ".", "/") or p.name in ("", ".", ".."):      # refused as it stands ('..' is no folder of its own)
        return p
    if ".." in p.parts or (not p.is_absolute() and p.parts[0].startswith("~")):
        return Path(os.path.normpath(os.path.abspath(p)))
    return p


def check_destination(out_dir, force):
    """Refuse to replace an existing folder unless forced and written by this tool as a run, and
    holding nothing but a run's outputs; a file in the way always. Nothing is created."""
    out_dir = out_path(out_dir)
    check_name(out_dir)
    if out_dir.is_symlink():
        # replaced, the link would go and a folder stand in its place; written through, the outputs
        # would land elsewhere: neither is what --out names
        raise OutputError(f"{out_dir}: --out = {str(out_dir)!r}: {link_words(out_dir)} (nothing was run or written)")
    if str(out_dir) in ("", ".", "/") or out_dir.name in ("", ".", ".."):
        raise OutputError(f"{out_dir}: --out = {str(out_dir)!r}: give a folder of its own (not '.', '..' or '/')")
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"{out_dir}: --out = {str(out_dir)!r}: is {_what_is(out_dir)}; give a folder")
    if out_dir.exists() and not force:
        raise OutputError(f"{out_dir}: --out = {str(out_dir)!r}: already exists; pass --force to replace it "
                          "(nothing was run or written)")
    why = _why_force_may_not_replace(out_dir) if out_dir.exists() else None
    if why:
        raise OutputError(f"{out_dir}: --force: {why} (nothing was run or written)")


def _why_force_may_not_replace(folder):
    """Why a run's ``--force`` may not replace the existing folder ``folder``, or None where it may:
    an empty folder, or a run's folder of this tool's holding only what that run wrote, that can be
    renamed away and removed (found before flying, not after)."""
    stuck = _why_not_removable(folder)
    if stuck:
        return stuck
    if not any(folder.iterdir()):
        return None
    odd = marker_not_a_file(folder)
    if odd:
        return (f"its {MARKER} is {odd}, not the marker file this tool writes, so the folder is not "
                "replaced; give another --out")
    if not written_by_us(folder):
        return f"this folder was not written by acrc-jsb (no {MARKER} in it), so it is not replaced; give another --out"
    kind = marker_kind(folder)
    if kind not in ("run", None):
        return (f"this folder holds an acrc-jsb {str(kind).replace('acrc-jsb ', '')}, not a run, so it is not "
                "replaced; give another --out")
    if not marker_files(folder):
        return (f"its {MARKER} does not list the files the run wrote (its \"files\" as a list of names: edited, or "
                "from a version before it listed them), so what the folder "
                "holds cannot be told from what the user put there; it is not replaced; give another --out")
    foreign = _not_run_outputs(folder)
    if foreign:
        linked = _linked(folder / foreign[0])
        what = f"{linked}, and a run writes regular files of its own only" if linked and RUN_WRITES.fullmatch(foreign[0]) \
            and foreign[0] in (marker_files(folder) or set()) else \
            "a folder, and a run writes files only" if (folder / foreign[0]).is_dir() and not \
            (folder / foreign[0]).is_symlink() else \
            f"which the run that wrote this folder did not write (its {MARKER} does not list it)" \
            if RUN_WRITES.fullmatch(foreign[0]) else "which a run does not write"
        return (f"the folder also holds {foreign[0]!r}, {what}, so it is not replaced; move it away or give another "
                "--out")
    return None


FS_IOC_GETFLAGS = 0x80086601                     # Linux's ioctl for a file's attributes (lsattr)
FS_UNREMOVABLE_FL = {0x10: "immutable", 0x20: "append-only"}    # chattr +i, +a: no rename, no removal


def _attribute_flags(path):
    """The file attributes of ``path`` (0 where the system or file system has none to tell)."""
    import fcntl
    import struct

    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0))
    except OSError:
        return 0
    try:
        return struct.unpack("i", fcntl.ioctl(fd, FS_IOC_GETFLAGS, struct.pack("i", 0)))[0]
    except (OSError, ValueError):
        return 0
    finally:
        os.close(fd)


def unchangeable(path):
    """"immutable" or "append-only" where ``path`` has that attribute (chattr +i, +a: its entries
    cannot be renamed or removed), else None."""
    flags = _attribute_flags(path)
    return next((name for bit, name in FS_UNREMOVABLE_FL.items() if flags & bit), None)


def _mount_points():
    """Every mount point of this process's view (/proc/self/mountinfo), as absolute paths."""
    try:
        with open("/proc/self/mountinfo", encoding="utf-8", errors="surrogateescape") as f:
            lines = f.read().splitlines()
    except OSError:
        return []
    out = []
    for line in lines:
        parts = line.split(" ")
        if len(parts) > 4:               # the mount point, its spaces and tabs written in octal
            out.append(re.sub(r"\\([0-7]{3})", lambda m: chr(int(m.group(1), 8)), parts[4]))
    return out


def is_mount_point(path):
    """Whether ``path`` (a folder or a bind-mounted file) is a mount point."""
    return os.path.ismount(path) or os.path.realpath(path) in _mount_points()


def _why_not_removable(folder):
    """Why ``folder`` could not be renamed away and removed, or None: it or anything in it a mount
    point, or immutable or append-only, or a folder in it that this user may not change."""
    real = os.path.realpath(folder)
    mounted = [m for m in _mount_points() if m == real or m.startswith(real.rstrip("/") + "/")]
    if os.path.ismount(folder) or mounted:
        inner = [m for m in mounted if m != real]
        what = f"{os.path.relpath(inner[0], real)!r} in this folder is" if inner else "this folder is"
        return f"{what} a mount point, which cannot be renamed or removed, so it is not replaced; give another --out"
    for root, dirs, files in os.walk(folder):
        for p in [Path(root)] + [Path(root) / n for n in dirs + files]:
            bad = unchangeable(p)
            if bad:
                return (f"{'this folder' if p == folder else repr(str(p.relative_to(folder)))} is {bad} (chattr), so "
                        "it cannot be removed and the folder is not replaced; give another --out")
        if not os.access(root, os.W_OK | os.X_OK):
            return (f"{'this folder' if Path(root) == folder else repr(str(Path(root).relative_to(folder)))} may not be "
                    "changed by this user, so what is in it cannot be removed and the folder is not replaced; give "
                    "another --out")
    return None


_HELD = {}          # lock files this process holds for its whole life (resumable studies)
_FDS = {}           # {lock path: the open file that holds its lock}


def take_lock(lock, out, hold_for_process=False):
    """Take ``lock`` (a file beside the folder ``out``): of two processes writing one folder exactly
    one wins. The lock is the system's (``flock`` on the open file), so it goes with the process
    that holds it, however that process ends: a lock file left by one that is gone is simply taken,
    and the run says so. The file holds the holder's process id, for the message. With
    ``hold_for_process``, it is held until this process exits (and this process may take it again)."""
    import atexit
    import errno
    import fcntl

    lock = Path(lock)
    if hold_for_process and str(lock) in _HELD:
        return
    in_the_way = OutputError(f"{lock}: --out = {str(out)!r}: is in the way of the folder's lock (it is not a lock "
                             "file this tool writes); remove it or give another --out (nothing was run)")
    for _ in range(50):
        try:
            created = _create_holding_pid(lock, out)
        except OSError as exc:
            if lock.is_symlink() or lock.exists():
                created = False          # there already, as the open below finds it
            else:
                raise OutputError(f"{lock.parent}: --out = {str(out)!r}: cannot write there: "
                                  f"{cannot_write_words(lock.parent, exc)} (nothing was run)") from None
        try:
            fd = os.open(lock, os.O_RDWR | os.O_NOFOLLOW)
        except FileNotFoundError:        # removed by its holder as it let go, between the two: again
            continue
        except OSError as exc:
            if exc.errno in (errno.ELOOP, errno.EISDIR, errno.ENXIO, errno.EACCES) and (lock.is_symlink() or
                                                                                       lock.exists()):
                raise in_the_way from None
            raise OutputError(f"{lock.parent}: --out = {str(out)!r}: cannot write there: "
                              f"{cannot_write_words(lock.parent, exc)} (nothing was run)") from None
        import stat

        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise in_the_way
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            held_by = os.read(fd, 64).decode(errors="replace").split()
            os.close(fd)
            pid = held_by[0] if held_by else "?"
            raise OutputError(f"{out}: --out = {str(out)!r}: another acrc-jsb process ({pid}) is writing this "
                              f"folder (its lock: {lock}); wait for it, or give another --out") from None
        try:                         # still the file at that name (not one a holder removed as we opened it)?
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if not same:
            os.close(fd)
            continue
        left = os.read(fd, 65).decode(errors="replace")
        if os.fstat(fd).st_nlink > 1 or not re.fullmatch(r"\d+( [^\n]*)?\n", left):
            os.close(fd)             # a file of someone's (what this tool writes is its process id, one line,
            raise in_the_way         # from the moment the file exists; an empty one is not), or a hard link
        left = left.strip()          # to one: never truncated, written or removed
        if not created:              # a lock file no process holds any more: taken over
            print(f"acrc-jsb: took over {lock}, a lock that no process holds any more (written by process "
                  f"{left.split()[0]})", file=sys.stderr)
        try:
            os.ftruncate(fd, 0)
            os.lseek(fd, 0, os.SEEK_SET)
            os.write(fd, f"{os.getpid()}\n".encode())
        except OSError as exc:       # a full disk: found here, before anything flies
            lock.unlink(missing_ok=True)
            os.close(fd)
            raise OutputError(f"{lock}: --out = {str(out)!r}: cannot write there: {exc.strerror or exc} "
                              "(nothing was run)") from None
        _FDS[str(lock)] = fd
        if hold_for_process:
            _HELD[str(lock)] = True
            atexit.register(release_lock, lock)
        return
    raise OutputError(f"{out}: --out = {str(out)!r}: the folder's lock cannot be taken")


def _create_holding_pid(lock, out):
    """Create the lock file ``lock`` with this process's id in it, if there is none: written to a
    temporary file beside it (``.NAME.acrc-tmp-<pid>-lock``, which :func:`clean_dead` removes if the
    process dies meanwhile) and linked to its name, so that a lock file of this tool's is never
    empty, and an empty one is someone's. Whether it was created here; an OSError where nothing
    can be written there (a read-only folder, a full disk)."""
    import errno

    pid = f"{os.getpid()}\n".encode()
    tmp = lock.with_name(f".{Path(out).name}.{TMP_TAG}-{os.getpid()}-lock")
    try:
        fd = os.open(tmp, os.O_CREAT | os.O_TRUNC | os.O_WRONLY | os.O_NOFOLLOW, 0o666)
        try:
            os.write(fd, pid)
        finally:
            os.close(fd)
        try:
            os.link(tmp, lock)
            return True
        except FileExistsError:
            return False
        except OSError as exc:           # a file system without hard links: created and written at once
            if exc.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.EMLINK, errno.ENOSYS):
                raise
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY | os.O_NOFOLLOW, 0o666)
        except FileExistsError:
            return False
        try:
            os.write(fd, pid)
        finally:
            os.close(fd)
        return True
    finally:
        try:
            os.unlink(tmp)
        except OSError:
            pass


def held_lock_fds():
    """The descriptors of the locks this process holds (:func:`take_lock`)."""
    return list(_FDS.values())


def release_lock(lock):
    """Remove the lock file, then let the lock go (in that order: one who opened the old file meanwhile
    finds it is no longer the file at that name, and tries again)."""
    lock = Path(lock)
    fd = _FDS.pop(str(lock), None)
    if fd is None:
        return
    try:
        lock.unlink(missing_ok=True)
    except OSError:
        pass
    try:
        os.close(fd)
    except OSError:        # closed already (by code that is not ours): the lock went with it
        pass


def release_held():
    """Release the locks this process holds for its life (an interrupted study, at its exit)."""
    for lock in list(_HELD):
        release_lock(lock)
        _HELD.pop(lock, None)


TMP_TAG = "acrc-tmp"          # .NAME.acrc-tmp-<pid>-XXXX: a run's temporary folder beside NAME


def clean_dead(out):
    """Remove the temporary folders that runs which died left beside the folder ``out`` (their
    names carry the tag and the dead process's id; nothing else is touched); return them. Called
    by whatever claims the folder's lock (a run, or a study taking the name over)."""
    import glob

    out, cleaned = Path(out), []
    head = f".{out.name}.{TMP_TAG}-"
    for p in out.parent.glob(f"{glob.escape(head)}*"):      # a name may hold * ? [
        pid = p.name[len(head):].split("-", 1)[0]
        if p.is_dir() and not p.is_symlink() and pid.isdigit() and not _pid_alive(int(pid)):
            shutil.rmtree(p, ignore_errors=True)
            cleaned.append(p)
        elif p.name.endswith("-lock") and p.is_file() and not p.is_symlink() and pid.isdigit() and \
                not _pid_alive(int(pid)):        # a lock file being made when its process died
            p.unlink(missing_ok=True)
            cleaned.append(p)
    return cleaned


def part_of(out, path):
    """What ``path`` is of the output folder ``out``: the folder, inside it, or a name the tool keeps
    beside it (its lock, temporary and kept names); None where it is none of these. A file asked
    for by another option (``--json``) at such a name would be lost or would break the study."""
    o, p = Path(os.path.realpath(out)), Path(os.path.realpath(path))
    if p == o:
        return "the --out folder itself"
    if o in p.parents:
        return "inside the --out folder"
    if p.parent == o.parent:
        n, base = p.name, o.name
        if n == f".{base}.lock":
            return "the --out folder's lock"
        if n.startswith((f".{base}.{TMP_TAG}-", f".{base}.acrc-old-")):
            return "a temporary name of the --out folder"
        if n == f"{base}.partial" or n.startswith((f"{base}.partial.kept-", f"{base}.kept-")):
            return "a name the --out folder's interrupted or kept results take"
    return None


def remove_empty(folders):
    """Remove ``folders`` (deepest first) where they are empty; stop at the first that is not (one
    that was never made, the claim having failed above it, is passed over)."""
    for p in folders:
        try:
            Path(p).rmdir()
        except FileNotFoundError:
            continue
        except OSError:
            break


def give_up_lock(lock):
    """Release a lock this process took (held for its life or not); one it never took is left alone."""
    release_lock(lock)
    _HELD.pop(str(lock), None)


def _missing_parents(folder):
    """The folders above ``folder`` that do not exist yet, deepest first."""
    out, p = [], Path(folder)
    while not p.exists() and p != p.parent:
        out.append(p)
        p = p.parent
    return out


def cannot_write_words(folder, exc):
    """Why a file could not be made in ``folder`` (or ``folder`` itself), in words: the system's, but
    where it says "No such file or directory" of a folder that is there, or below one that is there
    (a virtual file system, /proc, which lets no file or folder be made), that."""
    import errno

    dangling = dangling_parent(folder) if getattr(exc, "errno", None) in (errno.EEXIST, errno.ENOENT) else None
    if dangling is not None:             # mkdir -p through a link to nothing: "File exists"
        return f"{dangling} is a symbolic link to nothing ({os.readlink(dangling)!r}), so no folder can be made through it"
    if getattr(exc, "errno", None) == errno.ENOENT:
        there = next((p for p in [Path(folder), *Path(folder).parents] if p.exists()), None)
        if there is not None and there.is_dir():      # there, yet nothing can be made in it
            what = "no file can be made in this folder" if there == Path(folder) else \
                f"no folder can be made in {there}"
            return f"{what} (a virtual file system, such as /proc; the system says \"No such file or directory\")"
    return str(getattr(exc, "strerror", None) or exc)


def check_parent(parent, given, field="--out"):
    """A folder whose entries cannot be renamed or removed (chattr +a, +i) cannot take a folder or
    file renamed into place, nor give back the lock and temporary files written there: refused
    before anything is written in it."""
    bad = unchangeable(parent)
    if bad:
        raise OutputError(f"{parent}: {field} = {str(given)!r}: its folder is {bad} (chattr), so nothing written "
                          "there could be renamed into place or removed; give another (nothing was run)")


class Destination:
    """An output folder claimed before anything is flown, written all at once at the end.

    Claiming: the folder's parent is created (or the claim fails, with nothing flown); a lock file
    beside the folder is created exclusively (of two runs into one folder exactly one wins; a lock
    whose process has died is taken over); temporary folders of dead runs beside it
    (``.NAME.acrc-tmp-<pid>-*``) are removed; the temporary folder this run writes into is created
    now, so a read-only or full parent is found before the flight. :meth:`commit` moves it into
    place (``NAME`` or ``NAME.partial``); :meth:`abandon` removes it, and the parents the claim
    created where they are still empty. Folders follow the umask.
    """

    def __init__(self, out_dir, force=False, kind="run"):
        out = out_path(out_dir)
        if str(out) in ("", ".", "/") or out.name in ("", ".", ".."):
            raise OutputError(f"{out}: --out = {str(out_dir)!r}: give a folder of its own (not '.', '..' or '/')")
        self.out, self.force, self.kind = out, force, kind
        self.cleaned, self.written = [], None     # written: the metrics document, once it has landed
        check_destination(out, force)
        parent = out.parent
        self.created = _missing_parents(parent)
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            self._remove_created()
            in_way = next((p for p in [parent, *parent.parents] if p.exists() and not p.is_dir()), None)
            if in_way is not None:         # /dev/null/x: "File exists" said nothing of what is in the way
                raise OutputError(f"{in_way}: --out = {str(out_dir)!r}: is {_what_is(in_way)}, not a folder, so no "
                                  "folder can be made in it (nothing was run)") from None
            refuse_dangling_parent(parent, out_dir)
            raise OutputError(f"{parent}: --out = {str(out_dir)!r}: its folder cannot be created: "
                              f"{cannot_write_words(parent, exc)} (nothing was run)") from None
        if not parent.is_dir():
            raise OutputError(f"{parent}: --out = {str(out_dir)!r}: its parent is not a folder (nothing was run)")
        check_parent(parent, out_dir)
        self.lock = parent / f".{out.name}.lock"
        try:
            take_lock(self.lock, self.out)
        except OutputError:
            self._remove_created()
            raise
        try:
            self._clean_dead()
            self.tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.{TMP_TAG}-{os.getpid()}-", dir=parent))
            os.chmod(self.tmp, 0o777 & ~_umask())
        except OSError as exc:
            self.release()
            self._remove_created()
            raise OutputError(f"{parent}: --out = {str(out_dir)!r}: cannot write there: "
                              f"{cannot_write_words(parent, exc)} (nothing was run)") from None

    def _clean_dead(self):
        self.cleaned += clean_dead(self.out)

    def commit(self, partial=False):
        """Move the written folder into place; return where it landed. Where a folder this tool did
        not write has appeared in the way meanwhile, what was flown is kept beside it, under a
        name of its own, and :class:`RuntimeFault` says where."""
        from ..errors import RuntimeFault

        target = self.out.with_name(self.out.name + ".partial") if partial else self.out
        mark(self.tmp, self.kind)
        if partial and (target.is_symlink() or target.exists()):
            # an earlier interrupted run's folder (even with --force: it holds a flight), or someone
            # else's: kept; this one lands beside it
            kept = _free_name(target)
            self.tmp.rename(kept)
            self.release()
            return kept
        if target.is_symlink() or target.exists():
            # replaced only where --force was given and it is still what --force may replace (a run's
            # folder holding only what that run wrote); anything else, even this tool's, is kept
            # (the --force predicate checks that it can be removed: walked once, not twice)
            replaceable = not target.is_symlink() and target.is_dir() and (
                (not any(target.iterdir()) and _why_not_removable(target) is None) or
                (self.force and _why_force_may_not_replace(target) is None))
            old = target.with_name(f".{target.name}.acrc-old-{os.getpid()}")
            moved = False
            if replaceable:
                try:                            # made unremovable in the moment since: kept as below
                    target.rename(old)
                    moved = True
                    self.tmp.rename(target)
                except OSError:
                    if moved:
                        old.rename(target)
                    replaceable = False
            if not replaceable:
                kept = _free_name(target)
                self.tmp.rename(kept)
                self.release()
                raise RuntimeFault(f"{target}: appeared while the run flew and is not a folder this run may replace "
                                   f"(someone else's, another command's, one that cannot be removed, or --force not "
                                   f"given), so it is left as it is; what was flown is in {kept}")
            shutil.rmtree(old, ignore_errors=True)
            if os.path.lexists(old):        # made unremovable while the run flew (checked before it)
                print(f"acrc-jsb: warning: the folder this run replaced could not be removed wholly; what is left "
                      f"of it is in {old}", file=sys.stderr)
        else:
            self.tmp.rename(target)
        self.release()
        return target

    def abandon(self):
        shutil.rmtree(self.tmp, ignore_errors=True)
        self.release()
        self._remove_created()

    def _remove_created(self):
        remove_empty(self.created)                # deepest first; only where still empty

    def release(self):
        release_lock(self.lock)


def _free_name(target):
    """``NAME.kept-<UTC time>`` beside ``target``, not taken yet."""
    import datetime

    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H-%M-%SZ")
    cand, k = target.with_name(f"{target.name}.kept-{stamp}"), 1
    while cand.exists() or cand.is_symlink():
        k += 1
        cand = target.with_name(f"{target.name}.kept-{stamp}-{k}")
    return cand


def metrics_document(scenario, results, partial=False):
    doc = {"scenario": scenario.name, "source": Path(scenario.source).name, "aircraft": scenario.aircraft,
           "complete": not partial, "controllers": {}}
    for r in results:
        m = {"status": r.status}
        if r.reason:
            m["reason"] = r.reason
        if len(r.timeseries):
            m.update(summarize(r.timeseries))
        m.update(r.extra)
        doc["controllers"][r.controller] = m
    return doc


def write_run(out_dir, scenario, results, plots=True, force=True, partial=False, command_line=None):
    """Write everything for one scenario run, all or nothing; return the metrics document.

    ``out_dir`` is a :class:`Destination` claimed before the flight, or a path (claimed now). With
    ``partial`` (an interrupted run), ``metrics.json`` says ``"complete": false`` and the folder is
    ``NAME.partial``, so it can never be taken for a finished run. A write that fails (the disk is
    full, the folder turned read-only) removes what it wrote and raises :class:`RuntimeFault`.
    SIGINT and SIGTERM are held back while it writes and raised once it is done.
    """
    from ..interrupts import deferred, interrupt_for

    dest = out_dir if isinstance(out_dir, Destination) else Destination(out_dir, force)
    pending = []
    with deferred(pending):            # a signal now is raised once everything is written
        doc, target = _write(dest, dest.tmp, scenario, results, plots, partial, command_line)
        doc["written_to"] = str(target)
        dest.written = doc
    if pending:
        exc = interrupt_for(pending[0])
        exc.written = doc                  # what was written, complete, before the signal is honoured
        raise exc
    return doc


def _secondary(dest, what, make):
    """Figures and the report: a bug in drawing them never costs what was flown (a warning, and the
    folder without them); a failed write (OSError) is a failed write like any other."""
    try:
        return make()
    except OSError:
        raise
    except Exception as exc:
        from ..errors import one_line

        why = one_line(f"{type(exc).__name__}: {exc}")
        print(f"acrc-jsb: warning: {dest.out}: {what}: {why[:200]}{'...' if len(why) > 200 else ''}", file=sys.stderr)
        return None


def _write(dest, tmp, scenario, results, plots, partial, command_line):
    from ..errors import RuntimeFault
    from . import report

    try:
        for r in results:
            r.timeseries.to_csv(tmp / f"timeseries_{r.controller}.csv", index=False, float_format="%.9g")
        doc = metrics_document(scenario, results, partial)
        (tmp / "metrics.json").write_text(dumps(doc))
        figures = []
        if plots:
            runs = {r.controller: r.timeseries for r in results if len(r.timeseries)}
            figures = _secondary(dest, "the figures were not drawn", lambda: plotting.save_all(
                runs, tmp, scenario.name, condition=report.condition_text(scenario))) or []
        _secondary(dest, "report.html was not written",
                   lambda: report.write_report(tmp, doc, scenario, command_line or "(from Python)", figures))
        target = dest.commit(partial)
    except OSError as exc:
        dest.abandon()
        raise RuntimeFault(f"{dest.out}: the outputs cannot be written: {exc.strerror or exc}; nothing was left "
                           "half-written") from None
    except BaseException:
        dest.abandon()
        raise
    return doc, target


def comparison_table(doc):
    """A short text table of the main metrics, one row per controller."""
    keys = (("status", "status", "{}"), ("altitude_error_rms_m", "h err RMS [m]", "{:.3f}"),
            ("altitude_error_max_abs_m", "h err max [m]", "{:.3f}"),
            ("altitude_error_final_abs_m", "h err last 10 s [m]", "{:.3f}"),
            ("airspeed_max_dev_kmh", "V dev max [km/h]", "{:.3f}"),
            ("alpha_max_dev_deg", "alpha dev max [deg]", "{:.3f}"))
    header = ["controller"] + [k[1] for k in keys]
    rows = [header]
    for name, m in doc["controllers"].items():
        rows.append([name] + [fmt.format(m[k]) if k in m else "-" for k, _, fmt in keys])
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = ["  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths))) for r in rows]
    lines.insert(1, "-" * len(lines[0]))
    notes = [f"  {name}: {m['status']}: {m['reason']}" for name, m in doc["controllers"].items() if m.get("reason")]
    head = f"scenario {doc['scenario']} ({doc.get('aircraft', '')})" + ("" if doc.get("complete", True) else ", PARTIAL")
    return head + "\n" + "\n".join(lines + notes)
