//! The sun, the seasons, temperatures and energy: Mars24 sun position,
//! air and internal temperature, solar recharge and the battery.
