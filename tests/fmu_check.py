#!/usr/bin/python3
"""fmu_check.py -- an FMI 2.0 co-simulation FMU against the rules the standard
states for its archive and modelDescription.xml, and its value references
against the checked-in list.

usage: fmu_check.py NAME.fmu DEST_DIR VR_LIST [--write-vr]
  (FMI 2.0 or 3.0; an FMI 3.0 FMU has the same references, and time)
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


TYPES3 = {"Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64",
          "UInt64", "Boolean", "String", "Binary", "Enumeration", "Clock"}


def check_cs(root, names, token, platform):
    """The description's name and TOKEN attribute (2.0: guid, 3.0:
    instantiationToken), its CoSimulation element with a modelIdentifier, and
    that identifier's shared object under binaries/PLATFORM in the archive;
    the CoSimulation element, or None when there is none."""
    for a in ("modelName", token):
        if not root.get(a):
            fail(f"fmiModelDescription has no {a}")
    cs = root.find("CoSimulation")
    if cs is None or not cs.get("modelIdentifier"):
        fail("no CoSimulation element with a modelIdentifier")
        return None
    so = f"binaries/{platform}/{cs.get('modelIdentifier')}.so"
    if so not in names:
        fail(f"{so} is not in the archive")
    return cs


def check3(root, names, vr_list, write_vr):
    """FMI 3.0 (sections 2.4.7, 2.4.8): typed variables, one independent
    variable, ModelStructure by value reference."""
    cs = check_cs(root, names, "instantiationToken", "x86_64-linux")
    if cs is None:
        return
    units = {u.get("name") for u in root.findall("UnitDefinitions/Unit")}
    mv = root.find("ModelVariables")
    seen_names, seen_vr = set(), set()
    outputs, initial_unknowns, independents = [], [], 0
    pairs = {}
    for i, v in enumerate(list(mv), start=1):
        if v.tag not in TYPES3:
            fail(f"variable {i}: element {v.tag}")
            continue
        name, vr = v.get("name"), v.get("valueReference")
        caus = v.get("causality", "local")
        var = v.get("variability", "continuous" if v.tag in ("Float32", "Float64") else "discrete")
        where = f"variable {i} ({name})"
        if name in seen_names or vr in seen_vr:
            fail(f"{where}: the name or value reference {vr} is not unique")
        seen_names.add(name)
        seen_vr.add(vr)
        pairs[name] = vr
        if caus == "independent":
            independents += 1
            if v.tag not in ("Float32", "Float64") or v.get("start") is not None:
                fail(f"{where}: the independent variable is a float without start")
            continue
        if caus not in CAUSALITIES | {"structuralParameter"} or var not in VARIABILITIES:
            fail(f"{where}: causality {caus} / variability {var} unknown")
            continue
        if caus not in ALLOWED[var] and not (caus == "structuralParameter" and var in ("fixed", "tunable")):
            fail(f"{where}: causality {caus} with variability {var} is not allowed")
        if var == "continuous" and v.tag not in ("Float32", "Float64"):
            fail(f"{where}: only float variables may be continuous")
        start = v.get("start")
        initial = v.get("initial")
        if caus in ("parameter", "input") and start is None:
            fail(f"{where}: a {caus} needs a start value")
        if caus == "output":
            if initial in (None, "calculated") and start is not None:
                fail(f"{where}: a calculated output has no start value")
            outputs.append(vr)
            if initial in (None, "approx", "calculated"):
                initial_unknowns.append(vr)
        if v.tag in ("Float32", "Float64"):
            lo, hi = num(v.get("min", "-inf")), num(v.get("max", "inf"))
            if lo > hi or (start is not None and not (lo <= num(start) <= hi)):
                fail(f"{where}: start {start} outside [{lo}, {hi}]")
            u = v.get("unit")
            if u is not None and u not in units:
                fail(f"{where}: unit '{u}' is not in UnitDefinitions")
    if independents != 1:
        fail(f"{independents} independent variables, expected exactly 1")
    ms = root.find("ModelStructure")
    got_out = [u.get("valueReference") for u in ms.findall("Output")]
    got_init = [u.get("valueReference") for u in ms.findall("InitialUnknown")]
    if got_out != outputs:
        fail(f"ModelStructure lists {len(got_out)} Output elements, expected the {len(outputs)} outputs in order")
    if got_init != initial_unknowns:
        fail(f"ModelStructure lists {len(got_init)} InitialUnknown elements, expected {len(initial_unknowns)}")
    n = 0
    for line in open(vr_list):
        if line.startswith("#") or not line.strip():
            continue
        name, vr = line.split()
        n += 1
        if pairs.get(name) != vr:
            fail(f"{vr_list}: variable {name} (value reference {vr}): FMI 3.0 has {pairs.get(name)}")
    if not errors:
        print(f"FMI 3.0: {len(pairs)} variables (the {n} of {vr_list} with their references, and time), "
              f"{len(units)} units, the standard's rules hold")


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
    if root.tag == "fmiModelDescription" and root.get("fmiVersion") == "3.0":
        return check3(root, names, vr_list, write_vr)
    if root.tag != "fmiModelDescription" or root.get("fmiVersion") != "2.0":
        fail("the root is not fmiModelDescription fmiVersion 2.0")
    cs = check_cs(root, names, "guid", "linux64")
    if cs is None:
        return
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
