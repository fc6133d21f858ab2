#!/usr/bin/python3
"""fmu_check.py -- an FMI 2.0 co-simulation FMU against the rules the standard
states for its archive and modelDescription.xml, and its value references
against the checked-in list.

usage: fmu_check.py NAME.fmu DEST_DIR VR_LIST [--write-vr]
  unpacks the FMU into DEST_DIR (CRC-32 of each member checked) and checks:
  the archive's layout; unique variable names and value references; the
  causality/variability/initial combinations of the standard's tables;
  start values inside [min, max]; every unit declared in UnitDefinitions;
  ModelStructure's Outputs and InitialUnknowns; each name of VR_LIST still
  has its value reference (--write-vr: write the list instead).
"""
import sys
import zipfile
import xml.etree.ElementTree as ET

CAUSALITIES = {"parameter", "calculatedParameter", "input", "output", "local", "independent"}
VARIABILITIES = {"constant", "fixed", "tunable", "discrete", "continuous"}
# FMI 2.0, section 2.2.7: the combinations of causality and variability allowed
ALLOWED = {
    "constant": {"output", "local"},
    "fixed": {"parameter", "calculatedParameter", "local"},
    "tunable": {"parameter", "calculatedParameter", "local"},
    "discrete": {"input", "output", "local"},
    "continuous": {"input", "output", "local", "independent"},
}
TYPES = {"Real", "Integer", "Boolean", "String", "Enumeration"}

errors = []


def fail(msg):
    errors.append(msg)


def num(s):
    return float(s.replace("INF", "inf"))


def main():
    fmu, dest, vr_list = sys.argv[1:4]
    write_vr = "--write-vr" in sys.argv[4:]
    with zipfile.ZipFile(fmu) as z:
        bad = z.testzip()
        if bad:
            fail(f"{fmu}: member {bad} fails its CRC-32")
        names = z.namelist()
        z.extractall(dest)
    root = ET.parse(f"{dest}/modelDescription.xml").getroot()
    if root.tag != "fmiModelDescription" or root.get("fmiVersion") != "2.0":
        fail("the root is not fmiModelDescription fmiVersion 2.0")
    for a in ("modelName", "guid"):
        if not root.get(a):
            fail(f"fmiModelDescription has no {a}")
    cs = root.find("CoSimulation")
    if cs is None or not cs.get("modelIdentifier"):
        fail("no CoSimulation element with a modelIdentifier")
        return
    mid = cs.get("modelIdentifier")
    if f"binaries/linux64/{mid}.so" not in names:
        fail(f"binaries/linux64/{mid}.so is not in the archive")
    if root.find("ModelExchange") is not None:
        fail("a ModelExchange element: this FMU is co-simulation only")
    units = {u.get("name") for u in root.findall("UnitDefinitions/Unit")}
    svs = root.findall("ModelVariables/ScalarVariable")
    seen_names, seen_vr = {}, {}
    outputs, initial_unknowns = [], []
    for i, sv in enumerate(svs, start=1):
        name, vr = sv.get("name"), sv.get("valueReference")
        caus = sv.get("causality", "local")
        var = sv.get("variability", "continuous")
        where = f"variable {i} ({name})"
        if not name or vr is None:
            fail(f"{where}: no name or valueReference")
            continue
        if name in seen_names:
            fail(f"{where}: the name is also variable {seen_names[name]}'s")
        seen_names[name] = i
        types = [c for c in sv if c.tag in TYPES]
        if len(types) != 1:
            fail(f"{where}: {len(types)} type elements, expected 1")
            continue
        t = types[0]
        key = (t.tag, vr)
        if key in seen_vr:
            fail(f"{where}: value reference {vr} is also variable {seen_vr[key]}'s")
        seen_vr[key] = i
        if caus not in CAUSALITIES or var not in VARIABILITIES:
            fail(f"{where}: causality {caus} / variability {var} unknown")
            continue
        if caus not in ALLOWED[var]:
            fail(f"{where}: causality {caus} with variability {var} is not allowed")
        if var == "continuous" and t.tag != "Real":
            fail(f"{where}: only Real variables may be continuous")
        initial = sv.get("initial")
        start = t.get("start")
        # section 2.2.7: initial and start
        if caus == "parameter" and var in ("fixed", "tunable"):
            if initial not in (None, "exact"):
                fail(f"{where}: a parameter must be initial=exact")
            if start is None:
                fail(f"{where}: a parameter needs a start value")
        if caus == "input":
            if initial is not None:
                fail(f"{where}: an input has no initial attribute")
            if start is None:
                fail(f"{where}: an input needs a start value")
        if caus == "output":
            if initial not in (None, "exact", "approx", "calculated"):
                fail(f"{where}: output initial={initial}")
            if initial in (None, "calculated") and start is not None:
                fail(f"{where}: a calculated output has no start value")
            outputs.append(i)
            if initial in (None, "approx", "calculated"):
                initial_unknowns.append(i)
        if t.tag == "Real":
            lo = num(t.get("min", "-inf"))
            hi = num(t.get("max", "inf"))
            if lo > hi:
                fail(f"{where}: min {lo} > max {hi}")
            if start is not None and not (lo <= num(start) <= hi):
                fail(f"{where}: start {start} outside [{lo}, {hi}]")
            u = t.get("unit")
            if u is not None and u not in units:
                fail(f"{where}: unit '{u}' is not in UnitDefinitions")
        if t.tag == "Boolean" and start is not None and start not in ("true", "false", "0", "1"):
            fail(f"{where}: Boolean start '{start}'")
    ms = root.find("ModelStructure")
    if ms is None:
        fail("no ModelStructure")
        return
    got_out = [int(u.get("index")) for u in ms.findall("Outputs/Unknown")]
    got_init = [int(u.get("index")) for u in ms.findall("InitialUnknowns/Unknown")]
    if got_out != outputs:
        fail(f"ModelStructure/Outputs lists {len(got_out)} indices, expected the {len(outputs)} outputs in order")
    if got_init != initial_unknowns:
        fail(f"ModelStructure/InitialUnknowns lists {len(got_init)}, expected {len(initial_unknowns)} in order")
    # value references: a name keeps its reference
    pairs = {sv.get("name"): sv.get("valueReference") for sv in svs}
    if write_vr:
        with open(vr_list, "w") as f:
            f.write("# name value-reference of the Test 1 FMU's variables (tests/fmu.sh: a name must keep its\n"
                    "# reference; new names are appended by fmu_check.py --write-vr)\n")
            for sv in svs:
                f.write(f"{sv.get('name')} {sv.get('valueReference')}\n")
    else:
        n = 0
        for line in open(vr_list):
            if line.startswith("#") or not line.strip():
                continue
            name, vr = line.split()
            n += 1
            if name not in pairs:
                fail(f"{vr_list}: variable {name} (value reference {vr}) is gone")
            elif pairs[name] != vr:
                fail(f"{vr_list}: variable {name} moved from value reference {vr} to {pairs[name]}")
        print(f"value references: the {n} of {vr_list} are unchanged")
    counts = {}
    for sv in svs:
        c = sv.get("causality", "local")
        counts[c] = counts.get(c, 0) + 1
    print(f"{fmu}: {len(svs)} variables ({', '.join(f'{v} {k}' for k, v in sorted(counts.items()))}), "
          f"{len(units)} units, the standard's rules hold" if not errors else "")


main()
for e in errors:
    print("FAIL:", e)
sys.exit(1 if errors else 0)
