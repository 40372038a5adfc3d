"""Outdoor air against ANSI/ASHRAE Standard 62.1-2022, Ventilation Rate Procedure, for classrooms.

Table 6-1, Educational facilities, "Classrooms (age 9 plus)": Rp = 5 L/s per person (10 cfm) and
Ra = 0.6 L/s per m^2 (0.12 cfm/ft^2). Breathing-zone outdoor airflow Vbz = Rp Pz + Ra Az
(Eq. 6-1), zone outdoor airflow Voz = Vbz / Ez (Eq. 6-2).

Assumptions (stated in every table this module feeds): Ez = 1.0 (Table 6-4: ceiling supply of
cool air with ceiling return, as the simulated rooms are); the room's supply air is 100 %
outdoor air (no recirculation), so the outdoor airflow is the simulated supply flow Q.
"""

from __future__ import annotations

from pydantic import BaseModel, Field

STANDARD = "ANSI/ASHRAE Standard 62.1-2022, Table 6-1, Classrooms (age 9 plus)"
RP_LPS_PER_PERSON = 5.0
RA_LPS_PER_M2 = 0.6
EZ_CEILING_SUPPLY_COOL = 1.0
ASSUMPTIONS = (f"{STANDARD}: Rp = {RP_LPS_PER_PERSON:g} L/s per person, Ra = {RA_LPS_PER_M2:g} L/s per m2; "
               f"Voz = (Rp Pz + Ra Az) / Ez with Ez = {EZ_CEILING_SUPPLY_COOL:g} (Table 6-4, ceiling supply of "
               "cool air); outdoor air = the simulated supply flow (100 % outdoor air, no recirculation)")


class OutdoorAir(BaseModel):
    """One room configuration's outdoor air against the classroom rate (flows in L/s)."""

    occupants: int = Field(description="design occupancy Pz, persons")
    floor_area_m2: float = Field(description="zone floor area Az, m^2")
    outdoor_air_lps: float = Field(description="outdoor airflow provided (= supply flow), L/s")
    per_person_lps: float = Field(description="provided / Pz, L/s per person")
    per_area_lps_m2: float = Field(description="provided / Az, L/s per m^2")
    required_lps: float = Field(description="Voz = (Rp Pz + Ra Az) / Ez, L/s")
    ratio: float = Field(description="provided / required (>= 1 meets the rate)")
    meets: bool


def assess(supply_flow_m3s: float, occupants: int, floor_area_m2: float,
           ez: float = EZ_CEILING_SUPPLY_COOL) -> OutdoorAir:
    """Outdoor air of a room with supply flow Q (m^3/s), Pz occupants and Az floor area (m^2)."""
    provided = 1000.0 * supply_flow_m3s
    required = (RP_LPS_PER_PERSON * occupants + RA_LPS_PER_M2 * floor_area_m2) / ez
    ratio = provided / required if required > 0 else float("inf")
    return OutdoorAir(occupants=occupants, floor_area_m2=floor_area_m2, outdoor_air_lps=provided,
                      per_person_lps=provided / occupants if occupants else float("inf"),
                      per_area_lps_m2=provided / floor_area_m2, required_lps=required, ratio=ratio,
                      meets=ratio >= 1.0)
