#!/usr/bin/env bash
# The Windows library's check (nothing here can run Windows): cross-builds it with
# tools/build_windows.sh, then checks addons/sph_fluid/bin/sph_fluid.dll without loading it:
#   1. it is a PE32+ x86-64 DLL (the PE headers, read directly),
#   2. it exports gdext_rust_init, the entry_symbol of sph_fluid.gdextension (objdump -p),
#   3. it imports only DLLs that every Windows has (no MinGW runtime such as libgcc_s_seh-1.dll
#      or libwinpthread-1.dll, which a user would not have next to the game).
# Prints "windows: N passed, N failed" and appends "windows N N" to $SPH_RESULTS_FILE when set;
# a failed build counts one failure.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
cd "$ROOT_DIR"

dll=addons/sph_fluid/bin/sph_fluid.dll
phase windows

mkdir -p build
if ! tools/build_windows.sh >build/windows-build.log 2>&1; then
    tail -30 build/windows-build.log
    phase_check build 1 "tools/build_windows.sh failed (log: build/windows-build.log)"
    phase_report; exit 1
fi

# 1. The headers: MZ, "PE\0\0", machine x86-64 (0x8664), the DLL flag, optional header PE32+ (0x20b).
rc=0
detail="$(python3 - "$dll" <<'PY'
import struct, sys
data = open(sys.argv[1], "rb").read()
problems = []
if data[:2] != b"MZ":
    sys.exit("no MZ header")
pe = struct.unpack_from("<I", data, 0x3C)[0]
if data[pe:pe + 4] != b"PE\0\0":
    sys.exit("no PE signature")
machine, _, _, _, _, opt_size, flags = struct.unpack_from("<HHIIIHH", data, pe + 4)
magic = struct.unpack_from("<H", data, pe + 24)[0]
if machine != 0x8664:
    problems.append(f"machine {machine:#x}, not x86-64")
if not flags & 0x2000:
    problems.append("not a DLL")
if magic != 0x20B:
    problems.append(f"optional header magic {magic:#x}, not PE32+")
if problems:
    sys.exit("; ".join(problems))
print(f"PE32+ x86-64 DLL, {len(data)} bytes")
PY
)" 2>&1 || rc=$?
phase_check pe32plus "$rc" "$detail"

# 2. and 3. From the export and import tables.
if ! dump="$("$MINGW_PREFIX-objdump" -p "$dll" 2>&1)"; then
    phase_check exports 1 "$MINGW_PREFIX-objdump -p failed: $(tail -n1 <<<"$dump")"
    phase_check imports 1 "no import table read"
    phase_report; exit 1
fi
# Export table lines read "[ordinal] gdext_rust_init" (with an address column before on some).
if grep -qE '\]\s+gdext_rust_init$' <<<"$dump"; then
    phase_check exports 0 "exports gdext_rust_init"
else
    phase_check exports 1 "gdext_rust_init is not in the export table"
fi
mapfile -t dlls < <(sed -n 's/^\s*DLL Name: //p' <<<"$dump" | tr 'A-Z' 'a-z' | sort -u)
bad=()
for name in "${dlls[@]}"; do
    case "$name" in
        kernel32.dll|ntdll.dll|user32.dll|advapi32.dll|ws2_32.dll|userenv.dll|bcrypt.dll|\
        bcryptprimitives.dll|msvcrt.dll|shell32.dll|ole32.dll|oleaut32.dll|secur32.dll|\
        crypt32.dll|synchronization.dll|api-ms-win-*.dll) ;;
        *) bad+=("$name") ;;
    esac
done
if ((${#dlls[@]} == 0)); then
    phase_check imports 1 "no imported DLL found in the objdump output"
elif ((${#bad[@]} == 0)); then
    phase_check imports 0 "imports only system DLLs: ${dlls[*]}"
else
    phase_check imports 1 "imports DLLs that Windows does not ship: ${bad[*]}"
fi
phase_report
