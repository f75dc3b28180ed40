"""prctl.seas: waves and seas, and the ship in them.

* ``waves``: regular-wave kinematics (encounter frequency, paper eq. (7)-(8));
* ``spectra``: regular waves, any list of components, and wave spectra behind one ``Spectrum`` base
  (JONSWAP, Pierson-Moskowitz, Bretschneider, a measured spectrum from a file);
* ``sea_runs``: the ship in a sea of components (time series, batched Monte Carlo statistics);
* ``sea_plant``: the plant of a closed loop in a sea.
"""
