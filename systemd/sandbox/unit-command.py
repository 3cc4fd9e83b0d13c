#!/usr/bin/env python3
"""Prints the command a unit's ExecStart= runs, as systemd expands it, as one shell line:
env -i K=V ... COMMAND ARGS. For run.sh: the unit's own command line in its sandbox.

  unit-command.py UNIT_FILE INSTANCE [--etc FROM=TO]

Expands %i, %I and %% in Environment=, EnvironmentFile= and ExecStart=; reads the
Environment= lines in order, then the EnvironmentFile= files (a leading "-": optional),
which override them; then ${VAR} and $VAR in ExecStart=. --etc FROM=TO replaces the
configuration directory the unit was configured with (a scratch copy for a test).
Only what convoyd's units use: one ExecStart=, no quoting inside values, no drop-ins."""
import re
import shlex
import sys


def main():
    args = sys.argv[1:]
    if len(args) not in (2, 4) or (len(args) == 4 and args[2] != "--etc"):
        sys.exit(__doc__)
    unit, instance = args[0], args[1]
    frm, to = (args[3].split("=", 1) if len(args) == 4 else ("", ""))

    def spec(v):
        v = v.replace("%%", "\0").replace("%i", instance).replace("%I", instance).replace("\0", "%")
        return v.replace(frm, to) if frm else v

    env, files, exec_start, section = {}, [], None, None
    for line in open(unit):
        line = line.strip()
        if not line or line[0] in "#;":
            continue
        if line.startswith("["):
            section = line
            continue
        if section != "[Service]" or "=" not in line:
            continue
        key, value = line.split("=", 1)
        if key == "Environment":
            k, v = spec(value).split("=", 1)
            env[k] = v
        elif key == "EnvironmentFile":
            files.append(spec(value))
        elif key == "ExecStart":
            exec_start = spec(value)
    for f in files:
        optional = f.startswith("-")
        try:
            for line in open(f.lstrip("-")):
                line = line.strip()
                if line and line[0] not in "#;" and "=" in line:
                    k, v = line.split("=", 1)
                    env[k.strip()] = v.strip()
        except FileNotFoundError:
            if not optional:
                sys.exit(f"unit-command.py: {f}: not found (systemd would not start the unit)")
    if exec_start is None:
        sys.exit(f"unit-command.py: {unit}: no ExecStart=")
    argv = [re.sub(r"\$\{(\w+)\}|\$(\w+)", lambda m: env.get(m.group(1) or m.group(2), ""), w)
            for w in exec_start.split()]
    print(shlex.join(["env", "-i"] + [f"{k}={v}" for k, v in env.items()] + argv))


main()
