/* toughness.c: eps_b, G_c, K_Ic and strength of a threshold at a spacing (docs/model.md §5a). */
#include "toughness.h"

#include <math.h>

double toughness_E_prime(const material_props *mp)
{
    return 4.0 * mp->mu * (mp->lambda + mp->mu) / (mp->lambda + 2.0 * mp->mu);
}

toughness_t toughness_resolve(tough_input input, double value, const material_props *mp, double a)
{
    toughness_t t = {.input = input, .C = TOUGHNESS_C, .a = a, .E_prime = toughness_E_prime(mp)};
    double Ep = t.E_prime;
    switch (input) {
    case TOUGH_EPS_B:
        t.eps_b = value;
        t.G_c = t.C * Ep * value * value * a;
        break;
    case TOUGH_G_C:
        t.G_c = value;
        t.eps_b = sqrt(value / (t.C * Ep * a));
        break;
    case TOUGH_K_IC:
        t.G_c = value * value / Ep;
        t.eps_b = sqrt(t.G_c / (t.C * Ep * a));
        break;
    }
    t.K_Ic = input == TOUGH_K_IC ? value : sqrt(t.G_c * Ep);
    t.strength = Ep * t.eps_b;
    return t;
}

double toughness_C_bond_count(const material_props *mp)
{
    return sqrt(3.0) / 8.0 * (2.0 * mp->lambda + 5.0 * mp->mu) / toughness_E_prime(mp);
}

double toughness_max_spacing(const toughness_t *t, double eps_needed)
{
    return t->G_c / (t->C * t->E_prime * eps_needed * eps_needed);
}

const char *toughness_input_name(tough_input k)
{
    return k == TOUGH_G_C ? "G_c" : k == TOUGH_K_IC ? "K_Ic" : "eps_b";
}
