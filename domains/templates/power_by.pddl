; power_by: an outlet (a wall outlet, power strip, charger or base) powers a
; device, (powers O D). The robot stands at the outlet with a free hand and
; inserts the device's plug; the device is plugged, and powered when the
; outlet itself is powered and on. A wall outlet is powered and on; a power
; strip is powered when plugged in and on when switched on. "Plug in before
; activation": switching a device with a power_by edge on needs (powered D).
(define (domain momagraph-power-by)
  (:requirements :strips :typing)
  (:types agent place item - object
          portable fixed - item)
  (:constants robot - agent)
  (:predicates
    (at ?a - agent ?p - place)
    (located ?x - item ?p - place)
    (hand-free ?a - agent)
    (powers ?o - item ?d - item)
    (plugged ?d - item)
    (powered ?d - item)
    (on ?d - item))
  ; plug-in (skill: insert)
  (:action plug-in
    :parameters (?d - item ?o - fixed ?p - place)
    :precondition (and (powers ?o ?d) (located ?o ?p) (at robot ?p) (hand-free robot)
                       (powered ?o) (on ?o))
    :effect (and (plugged ?d) (powered ?d))))
