# expect: parts/cycle_partner.yaml:6:16: include cycle: include_cycle.yaml -> cycle_partner.yaml -> include_cycle.yaml
root:
  type: sequence
  children:
    - include: parts/cycle_partner.yaml
