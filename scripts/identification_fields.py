"""What the whole-arm scripts read from an `smc identify --whole-arm` output directory, without
a YAML library: the values and deviations of its smc-identification/1 files and of its
whole-arm.yaml's payload mass (docs/formats.md)."""


def read_ident(path):
    """{name: (value, stddev)} of an identification file's lines "  name: {value: V, stddev: S"
    (stddev NaN where the file gives none)."""
    params = {}
    with open(path) as f:
        for line in f:
            s = line.strip()
            if ": {value:" in s:
                name, rest = s.split(": {", 1)
                fields = dict(kv.split(": ", 1) for kv in rest.rstrip("}").split(", "))
                params[name] = (float(fields["value"]), float(fields.get("stddev", "nan")))
    return params


def read_payload_mass(path):
    """(value, stddev) of whole-arm.yaml's "  mass_kg: {value: V, stddev: S}" line."""
    with open(path) as f:
        for line in f:
            s = line.strip()
            if s.startswith("mass_kg: {value:"):
                fields = dict(kv.split(": ", 1) for kv in s.split(": {", 1)[1].rstrip("}").split(", "))
                return float(fields["value"]), float(fields["stddev"])
    raise ValueError(f"{path}: no payload mass_kg line")
