/* main.c: the rupert command line; the one place that wires engine, renderer and plots. */
#include <stdio.h>
int main(int argc, char **argv) { (void)argc; (void)argv; puts("rupert"); return 0; }
