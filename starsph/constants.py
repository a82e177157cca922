"""Physical constants in cgs, taken once from astropy.constants, so that no two parts of the code
use different values (Phantom's solar mass, 1.9891e33 g, differs from astropy's by 3.5e-4)."""
import astropy.constants as _c
import astropy.units as _u

G = _c.G.cgs.value                      # cm^3 g^-1 s^-2
c = _c.c.cgs.value                      # cm s^-1
k_B = _c.k_B.cgs.value                  # erg K^-1
m_H = _c.m_p.cgs.value                  # g (proton mass as the hydrogen mass unit)
a_rad = (4 * _c.sigma_sb / _c.c).cgs.value   # erg cm^-3 K^-4
solar_mass = _c.M_sun.cgs.value         # g
au = _u.au.to(_u.cm)                    # cm
pc = _u.pc.to(_u.cm)                    # cm
year = _u.yr.to(_u.s)                   # s
